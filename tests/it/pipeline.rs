//! Chapter 2: the transforms scene's boxes carry the product of their order of transformations
//! (shear included, through the hierarchy), the editable box and the robot arm follow their
//! parameters, and the arm's joints are the core's chain of model matrices.

use crate::harness::{self, step};
use bevy::prelude::*;
use graphics_sandbox::pipeline::PipelineParams;
use graphics_sandbox::pipeline::scenes::{ARM_BASE, ArmJoint, BOOK_ORDERS, OrderedBox, STAGES};
use graphics_sandbox::pipeline::transform::{Order, Transforms, arm_chain};
use graphics_sandbox::sandbox::{LoadScene, apply_assignment};

fn transforms_app(tag: &str) -> App {
    let mut app = harness::minimal(tag);
    app.world_mut()
        .write_message(LoadScene("transforms".into()));
    step(&mut app, 2);
    app
}

/// Each box's world matrix, by stage.
fn boxes(app: &mut App) -> [Mat4; 4] {
    let mut out = [Mat4::ZERO; 4];
    let world = app.world_mut();
    for (b, g) in world.query::<(&OrderedBox, &GlobalTransform)>().iter(world) {
        out[b.0] = g.to_matrix();
    }
    out
}

fn joints(app: &mut App) -> [Mat4; 5] {
    let mut out = [Mat4::ZERO; 5];
    let world = app.world_mut();
    for (j, g) in world.query::<(&ArmJoint, &GlobalTransform)>().iter(world) {
        out[j.0] = g.to_matrix();
    }
    out
}

fn set(app: &mut App, text: &str) {
    apply_assignment(app.world_mut(), text).unwrap_or_else(|e| panic!("{text}: {e}"));
    step(app, 2);
}

#[test]
fn each_box_of_fig_2_4_carries_the_product_of_its_order_and_the_fourth_follows_its_knobs() {
    let mut app = transforms_app("pipeline-orders");
    let m = boxes(&mut app);
    for (stage, order) in BOOK_ORDERS.iter().enumerate() {
        let want = Mat4::from_translation(STAGES[stage]) * Transforms::BOOK.model(*order);
        assert!(
            m[stage].abs_diff_eq(want, 1e-5),
            "box {stage} ({order}): {} against {want}",
            m[stage]
        );
    }
    // Rotated, then scaled along x: a shear, which only the hierarchy of three links can
    // hold (its x and y axes are no longer at right angles).
    let rst = m[1];
    assert!(
        rst.x_axis.truncate().dot(rst.y_axis.truncate()).abs() > 0.5,
        "{rst}"
    );
    let srt = m[0];
    assert!(srt.x_axis.truncate().dot(srt.y_axis.truncate()).abs() < 1e-5);
    // The fourth: each order the knob names, each transformation its slider.
    let p = PipelineParams::default();
    assert!(m[3].abs_diff_eq(
        Mat4::from_translation(STAGES[3]) * p.transforms().model(p.order.order()),
        1e-5
    ));
    for (text, order) in [
        ("tsr", Order::TSR),
        ("srt", Order::SRT),
        ("rst", Order::RST),
    ] {
        set(&mut app, &format!("pipeline.order={text}"));
        set(&mut app, "pipeline.scale=0.5");
        set(&mut app, "pipeline.angle=-30");
        set(&mut app, "pipeline.translate=2.5");
        let t = Transforms {
            scale: Vec3::new(0.5, 1.0, 1.0),
            axis: Vec3::Z,
            angle: -30.0,
            translation: Vec3::new(2.5, 0.0, 0.0),
        };
        let got = boxes(&mut app)[3];
        let want = Mat4::from_translation(STAGES[3]) * t.model(order);
        assert!(got.abs_diff_eq(want, 1e-5), "{text}: {got} against {want}");
        assert_eq!(
            boxes(&mut app)[..3],
            m[..3],
            "the book's three stay as they are"
        );
    }
}

#[test]
fn the_robot_arm_is_the_cores_chain_and_a_joint_moves_what_hangs_from_it() {
    let mut app = transforms_app("pipeline-arm");
    let check = |app: &mut App| {
        let p = app.world().resource::<PipelineParams>().clone();
        let (chain, held) = arm_chain(Mat4::from_translation(ARM_BASE), p.pose());
        let got = joints(app);
        for (i, (g, c)) in got.iter().zip(chain).enumerate() {
            assert!(g.abs_diff_eq(c, 1e-4), "joint {i}: {g} against {c}");
        }
        assert!(got[4].abs_diff_eq(held, 1e-4));
        got
    };
    let before = check(&mut app);
    set(&mut app, "pipeline.arm_elbow=10");
    let after = check(&mut app);
    assert!(after[0].abs_diff_eq(before[0], 1e-6), "the upper arm stays");
    for (i, (a, b)) in after.iter().zip(before).enumerate().skip(1) {
        assert!(!a.abs_diff_eq(b, 1e-3), "joint {i} hangs from the elbow");
    }
    set(&mut app, "pipeline.arm_fingers=45");
    let open = check(&mut app);
    assert!(open[1].abs_diff_eq(after[1], 1e-6));
    // The four segments are instances of one cube mesh and one sphere mesh.
    let world = app.world_mut();
    let meshes: std::collections::HashSet<AssetId<Mesh>> = world
        .query::<(&Mesh3d, &ChildOf)>()
        .iter(world)
        .filter(|(_, c)| world.get::<ArmJoint>(c.parent()).is_some_and(|j| j.0 < 4))
        .map(|(m, _)| m.id())
        .collect();
    assert_eq!(
        meshes.len(),
        2,
        "every segment is an instance of one cube and one sphere"
    );
}

#[test]
fn the_depth_scene_puts_its_pass_on_the_camera_only_while_shown_and_on() {
    use graphics_sandbox::pipeline::depth_scene::DepthDemoView;
    use graphics_sandbox::sandbox::camera::SandboxCamera;
    let mut app = harness::minimal("pipeline-depth-views");
    let demo = |app: &mut App| {
        let world = app.world_mut();
        world
            .query_filtered::<Option<&DepthDemoView>, With<SandboxCamera>>()
            .iter(world)
            .next()
            .unwrap()
            .cloned()
    };
    assert!(demo(&mut app).is_none(), "not in another scene");
    app.world_mut().write_message(LoadScene("depth".into()));
    step(&mut app, 2);
    let d = demo(&mut app).expect("the pass's inputs on the camera");
    assert!(d.test && !d.reverse);
    set(&mut app, "pipeline.depth_format=depth16");
    set(&mut app, "pipeline.reverse_z=true");
    let d = demo(&mut app).unwrap();
    assert_eq!(
        d.format,
        graphics_sandbox::pipeline::DepthFormatChoice::Depth16
    );
    assert!(d.reverse);
    // Reversed: the red cube's centre nearer the eye than the blue one's has the greater depth.
    let depth = |p: Vec3| {
        let c = d.clip_from_world * p.extend(1.0);
        c.z / c.w
    };
    use graphics_sandbox::pipeline::depth_scene::{BLUE, RED};
    assert!(depth(RED.0) > depth(BLUE.0));
    set(&mut app, "pipeline.enabled=false");
    assert!(
        demo(&mut app).is_none(),
        "a chapter switched off draws nothing"
    );
    set(&mut app, "pipeline.enabled=true");
    assert!(demo(&mut app).is_some());
    app.world_mut().write_message(LoadScene("empty".into()));
    step(&mut app, 2);
    assert!(demo(&mut app).is_none());
}

/// The pixels (render-size, rows from the top) whose centres the red cube covers, less a
/// pixel at its edge, from the pass's own matrix and the core's rasterization.
fn red_mask(clip_from_world: Mat4, w: u32, h: u32) -> Vec<bool> {
    use graphics_sandbox::pipeline::depth_scene::RED;
    use graphics_sandbox::pipeline::raster::{barycentric, inside};
    let (c, s) = RED;
    let corner = |i: u32| {
        let p =
            c + (Vec3::new((i & 1) as f32, ((i >> 1) & 1) as f32, ((i >> 2) & 1) as f32) - 0.5) * s;
        let q = clip_from_world * p.extend(1.0);
        let n = q.truncate() / q.w;
        Vec2::new(w as f32 * (n.x + 1.0) * 0.5, h as f32 * (1.0 - n.y) * 0.5)
    };
    let pts: Vec<Vec2> = (0..8).map(corner).collect();
    // The cube's silhouette is the union of its faces' triangles.
    let faces = [
        [0, 1, 3, 2],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 3, 7, 6],
        [0, 2, 6, 4],
        [1, 3, 7, 5],
    ];
    let covered = |q: Vec2| {
        faces.iter().any(|f| {
            [[f[0], f[1], f[2]], [f[0], f[2], f[3]]]
                .iter()
                .any(|t| barycentric(q, pts[t[0]], pts[t[1]], pts[t[2]]).is_some_and(inside))
        })
    };
    let mut mask = vec![false; (w * h) as usize];
    for y in 1..h - 1 {
        for x in 1..w - 1 {
            let at =
                |dx: f32, dy: f32| covered(Vec2::new(x as f32 + 0.5 + dx, y as f32 + 0.5 + dy));
            mask[(y * w + x) as usize] =
                at(0.0, 0.0) && at(1.0, 0.0) && at(-1.0, 0.0) && at(0.0, 1.0) && at(0.0, -1.0);
        }
    }
    mask
}

#[test]
fn with_the_near_plane_at_1e_4_and_16_bit_depth_the_blue_cube_shows_through_the_red() {
    use graphics_sandbox::pipeline::depth_scene::DepthDemoView;
    use graphics_sandbox::sandbox::camera::SandboxCamera;
    use graphics_sandbox::sandbox::quality::Quality;
    if !harness::gpu_or_skip("pipeline_depth") {
        return;
    }
    let size = UVec2::new(320, 180);
    let mut v = harness::Viewer::open(
        size,
        Quality::High,
        &["sandbox.msaa=false", "sandbox.shadows=false"],
    );
    v.show("depth");
    let shot = |v: &mut harness::Viewer, sets: &[&str]| {
        for s in sets {
            v.set(s);
        }
        let image = v.picture(4);
        let world = v.app.world_mut();
        let d = world
            .query_filtered::<&DepthDemoView, With<SandboxCamera>>()
            .iter(world)
            .next()
            .cloned()
            .expect("the depth pass's inputs");
        let mask = red_mask(d.clip_from_world, size.x, size.y);
        let (mut inside, mut red, mut blue) = (0, 0, 0);
        for (i, p) in image.pixels().enumerate() {
            if !mask[i] {
                continue;
            }
            inside += 1;
            let (r, b) = (p[0] as i32, p[2] as i32);
            if r > 2 * b + 20 {
                red += 1;
            }
            if b > 2 * r + 20 {
                blue += 1;
            }
        }
        println!("{sets:?}: {inside} pixels inside the red cube, {red} red, {blue} blue");
        if let Ok(dir) = std::env::var("SANDBOX_DEBUG_DIR") {
            let mut shown = image.clone();
            for (i, p) in shown.pixels_mut().enumerate() {
                if mask[i] {
                    p[1] = 255;
                }
            }
            let name = sets.join("_").replace(['=', '.'], "-");
            shown.save(format!("{dir}/{name}.png")).unwrap();
        }
        (image, mask, inside, red, blue)
    };
    let (near, _, inside, red, blue) = shot(
        &mut v,
        &["pipeline.near=1", "pipeline.depth_format=depth16"],
    );
    assert!(inside > 600, "the red cube covers {inside} pixels");
    assert_eq!(blue, 0, "near 1: nothing shows through");
    assert!(red * 10 > inside * 9, "{red} of {inside} red");
    let (_, _, inside, _, blue) = shot(&mut v, &["pipeline.near=0.0001"]);
    assert!(
        blue * 5 > inside,
        "near 1e-4, 16 bits: blue through red at {blue} of {inside}"
    );
    let (_, _, _, _, blue) = shot(
        &mut v,
        &["pipeline.depth_format=depth32f", "pipeline.reverse_z=true"],
    );
    assert_eq!(
        blue, 0,
        "reverse Z with a float buffer tells them apart at near 1e-4"
    );
    // Without the depth test (Fig. 2.13) the faces drawn last win: each cube's back faces over
    // its front ones, the blue cube (drawn second) over the red.
    let (off, mask, inside, _, blue) = shot(
        &mut v,
        &[
            "pipeline.near=1",
            "pipeline.reverse_z=false",
            "pipeline.depth_test=false",
        ],
    );
    assert!(
        blue * 5 > inside,
        "the blue cube drawn last covers the red: {blue} of {inside}"
    );
    // Inside the red cube's outline, where it is still red, its back faces (lit from behind,
    // darker) cover its front ones.
    let darker = near
        .pixels()
        .zip(off.pixels())
        .zip(&mask)
        .filter(|((a, b), m)| {
            **m && b[0] as i32 > 2 * b[2] as i32 + 20 && (b[0] as i32) + 20 < a[0] as i32
        })
        .count();
    assert!(
        darker * 10 > inside,
        "the red cube's back faces over its front ones at {darker} of {inside}"
    );
}
