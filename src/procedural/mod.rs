//! Chapter 4, procedural content. So far: the L-system engine ([`lsystem`]), the tree rule of
//! Prusinkiewicz et al. with its nine presets and the turtle mesher ([`tree`]), trees in the
//! palette and the `trees` scene, the rule editor in the panel, and `sandbox lsystem`.
//! Also the noise toolbox ([`noise`]: LCG, random-wave noise, turbulence, bias, gain) and the
//! turbulence terrain ([`terrain`], drawn by [`terrain_render`]) in the `terrain` scene.
//! Wood ([`wood`]), fur shells ([`fur`]) and noise textures ([`NoiseTextures`]).
//! Not yet: glTF export (see the README).

pub mod cli;
pub mod export;
pub mod fur;
pub mod lsystem;
pub mod noise;
pub mod terrain;
pub mod terrain_render;
pub mod wood;
pub mod tree;

use crate::sandbox::{
    Help, ParamRange, SandboxAppExt, SceneCtx, SceneDef, SpawnableDef, toast,
};
use bevy::asset::RenderAssetUsages;
use bevy::mesh::{Indices, PrimitiveTopology};
use bevy::prelude::*;
use lsystem::LSystem;

pub const ID: &str = "procedural";

#[derive(Reflect, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum TreeChoice {
    A,
    B,
    C,
    D,
    E,
    F,
    #[default]
    G,
    H,
    I,
    /// The rules written in the panel's editor.
    Custom,
}

impl TreeChoice {
    pub fn preset(self) -> Option<tree::TreePreset> {
        let name = match self {
            TreeChoice::A => "a",
            TreeChoice::B => "b",
            TreeChoice::C => "c",
            TreeChoice::D => "d",
            TreeChoice::E => "e",
            TreeChoice::F => "f",
            TreeChoice::G => "g",
            TreeChoice::H => "h",
            TreeChoice::I => "i",
            TreeChoice::Custom => return None,
        };
        tree::preset(name)
    }
}

#[derive(Reflect, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum NoiseChoice {
    /// The book's sum of random waves.
    #[default]
    Waves,
    /// Perlin lattice noise (the `noise` crate).
    Perlin,
}

#[derive(Reflect, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum HeightRemap {
    #[default]
    Linear,
    Sqrt,
    Square,
    Bias,
    Gain,
}

#[derive(Resource, Reflect, Clone, Debug)]
pub struct ProceduralParams {
    #[reflect(@Help("which tree the palette plants: a preset of Table 1, or the rules in the editor"))]
    pub tree: TreeChoice,
    #[reflect(@ParamRange::new(0.0, 16.0), @Help("derivation depth n (0: the paper's n for the preset)"))]
    pub steps: u32,
    #[reflect(@ParamRange::new(0.001, 0.05), @Help("world units per unit of the string (F(100) is a 100-unit trunk)"))]
    pub scale: f32,
    #[reflect(@ParamRange::new(3.0, 24.0), @Help("sides of each branch cone"))]
    pub sides: u32,
    #[reflect(@ParamRange::new(0.0, 45.0), @Help("random change of every turn and roll, degrees: each planted tree gets its own seed"))]
    pub jitter: f32,
    #[reflect(@Help("the noise N inside the turbulence: random waves or Perlin"))]
    pub noise: NoiseChoice,
    #[reflect(@ParamRange::new(17.0, 1025.0), @Help("terrain grid points per side"))]
    pub terrain_resolution: u32,
    #[reflect(@ParamRange::new(0.002, 0.2), @Help("terrain noise frequency s in T(s p)"))]
    pub terrain_scale: f32,
    #[reflect(@ParamRange::new(1.0, 12.0), @Help("turbulence octaves"))]
    pub octaves: u32,
    #[reflect(@ParamRange::new(1.0, 200.0), @Help("height of turbulence 1"))]
    pub terrain_height: f32,
    #[reflect(@Help("height remap: linear, square root, square, bias or gain (Fig. 4.5, 4.6)"))]
    pub remap: HeightRemap,
    #[reflect(@ParamRange::new(0.05, 0.95), @Help("the a of bias and gain"))]
    pub remap_a: f32,
    #[reflect(@ParamRange::new(-50.0, 100.0), @Help("lowered by this much: what falls below 0 is water"))]
    pub sea_offset: f32,
    #[reflect(@ParamRange::new(0.0, 1000000.0), @Help("noise seed"))]
    pub seed: u32,
    #[reflect(@ParamRange::new(0.0, 20.0), @Help("noise on the height before the colour lookup (exercise part 1)"))]
    pub color_noise: f32,
    #[reflect(@ParamRange::new(0.5, 40.0), @Help("wood: rings per unit from the axis"))]
    pub wood_rings: f32,
    #[reflect(@ParamRange::new(0.0, 1.0), @Help("wood: noise warp of the lookup point"))]
    pub wood_warp: f32,
    #[reflect(@ParamRange::new(0.0, 2.0), @Help("wood: turbulence added to the saw-tooth"))]
    pub wood_turbulence: f32,
    #[reflect(@Help("wood: early wood colour"))]
    pub wood_light: Srgba,
    #[reflect(@Help("wood: late wood (ring) colour"))]
    pub wood_dark: Srgba,
    #[reflect(@ParamRange::new(2.0, 64.0), @Help("fur: number of shells"))]
    pub fur_shells: u32,
    #[reflect(@ParamRange::new(0.02, 1.0), @Help("fur: length as a fraction of the radius"))]
    pub fur_length: f32,
    #[reflect(@ParamRange::new(1.0, 64.0), @Help("fur: repeats of the 32x32 tuft texture around the object"))]
    pub fur_density: f32,
    #[reflect(@Help("fur: colour"))]
    pub fur_color: Srgba,
}

impl ProceduralParams {
    pub fn wood_settings(&self, center: Vec3) -> wood::WoodSettings {
        let look = wood::WoodLook { rings: self.wood_rings, warp: self.wood_warp, turbulence: self.wood_turbulence };
        wood::settings(&look, self.wood_light.into(), self.wood_dark.into(), self.seed, center)
    }

    pub fn terrain_settings(&self) -> terrain::TerrainSettings {
        terrain::TerrainSettings {
            noise: match self.noise {
                NoiseChoice::Waves => terrain::NoiseKind::Waves,
                NoiseChoice::Perlin => terrain::NoiseKind::Perlin,
            },
            resolution: self.terrain_resolution,
            extent: 200.0,
            scale: self.terrain_scale,
            octaves: self.octaves,
            height: self.terrain_height,
            remap: match self.remap {
                HeightRemap::Linear => terrain::Remap::Linear,
                HeightRemap::Sqrt => terrain::Remap::Sqrt,
                HeightRemap::Square => terrain::Remap::Square,
                HeightRemap::Bias => terrain::Remap::Bias(self.remap_a),
                HeightRemap::Gain => terrain::Remap::Gain(self.remap_a),
            },
            sea_offset: self.sea_offset,
            seed: self.seed,
        }
    }
}

impl Default for ProceduralParams {
    fn default() -> Self {
        let t = terrain::TerrainSettings::default();
        Self {
            tree: TreeChoice::G,
            steps: 0,
            scale: 0.012,
            sides: 8,
            jitter: 0.0,
            noise: NoiseChoice::Waves,
            terrain_resolution: t.resolution,
            terrain_scale: t.scale,
            octaves: t.octaves,
            terrain_height: t.height,
            remap: HeightRemap::Linear,
            remap_a: 0.7,
            sea_offset: t.sea_offset,
            seed: t.seed,
            color_noise: 4.0,
            wood_rings: 6.0,
            wood_warp: 0.2,
            wood_turbulence: 0.6,
            wood_light: Srgba::new(0.78, 0.58, 0.36, 1.0),
            wood_dark: Srgba::new(0.42, 0.25, 0.12, 1.0),
            fur_shells: 24,
            fur_length: 0.18,
            fur_density: 5.0,
            fur_color: Srgba::new(0.85, 0.62, 0.32, 1.0),
        }
    }
}

/// The rules editor's text and the last rules that parsed.
#[derive(Resource, Clone)]
pub struct RuleEditor {
    pub text: String,
    pub good: LSystem,
    pub error: Option<String>,
}

impl Default for RuleEditor {
    fn default() -> Self {
        let p = tree::preset("g").expect("preset g");
        Self { text: p.rules_text(), good: p.lsystem(), error: None }
    }
}

impl RuleEditor {
    /// Parses the text; on success it becomes the rules custom trees use, on failure the last
    /// good rules stay and the error (with line and column) is kept for the panel.
    pub fn apply(&mut self) -> Result<(), String> {
        match LSystem::parse(&self.text) {
            Ok(l) => {
                self.good = l;
                self.error = None;
                Ok(())
            }
            Err(e) => {
                let msg = e.to_string();
                self.error = Some(msg.clone());
                Err(msg)
            }
        }
    }
}

/// What a planted tree was made from.
#[derive(Component, Clone, Debug)]
pub struct TreeSpec {
    pub label: String,
    pub steps: u32,
    pub segments: usize,
    /// Seed of the angle jitter (`procedural.jitter`).
    pub seed: u32,
    pub jitter: f32,
}

pub struct ProceduralPlugin;

impl Plugin for ProceduralPlugin {
    fn build(&self, app: &mut App) {
        app.add_chapter(ID, "Procedural (ch. 4)", "L-system trees, noise, turbulence terrain, wood, fur shells, glTF export")
            .add_params::<ProceduralParams>(ID)
            .init_resource::<RuleEditor>()
            .add_panel(ID, panel)
            .add_scene(SceneDef {
                name: "trees",
                group: ID,
                about: "the nine trees of Prusinkiewicz et al. 1996 (Fig. 8, Table 1), a to i",
                build: build_trees_scene,
            })
            .add_scene(SceneDef {
                name: "terrain",
                group: ID,
                about: "turbulence terrain with the book's colouring: water, green, brown, grey by height and slope",
                build: terrain_render::build_terrain_scene,
            })
            .add_spawnable(SpawnableDef { id: "tree", label: "L-system tree", group: ID, spawn: spawn_tree })
            .add_spawnable(SpawnableDef { id: "wood_block", label: "Wooden block", group: ID, spawn: spawn_wood_block })
            .add_spawnable(SpawnableDef { id: "fur_ball", label: "Furry ball", group: ID, spawn: spawn_fur })
            .add_systems(Update, update_wood.run_if(crate::sandbox::chapter_enabled(ID)))
            .add_shortcut(ID, "Palette: L-system tree", "plant the tree chosen in procedural.tree")
            .add_subcommand("lsystem", "derive an L-system and print it: sandbox lsystem --help", cli::run)
            .add_plugins(terrain_render::TerrainPlugin);
    }
}

/// Derives and meshes one tree: a preset at its own n (or `steps`), or the given rules.
pub fn build_tree(
    lsys: &LSystem,
    steps: u32,
    scale: f32,
    sides: u32,
    jitter: f32,
    seed: u32,
) -> Result<(Mesh, usize), String> {
    let modules = lsys.derive(steps)?;
    let segments = tree::interpret_jittered(&modules, jitter, seed);
    let m = tree::mesh(&segments, sides, scale);
    let mesh = Mesh::new(PrimitiveTopology::TriangleList, RenderAssetUsages::default())
        .with_inserted_attribute(Mesh::ATTRIBUTE_POSITION, m.positions)
        .with_inserted_attribute(Mesh::ATTRIBUTE_NORMAL, m.normals)
        .with_inserted_indices(Indices::U32(m.indices));
    Ok((mesh, segments.len()))
}

fn bark(ctx: &mut SceneCtx) -> Handle<StandardMaterial> {
    ctx.material(StandardMaterial {
        base_color: Color::srgb(0.36, 0.25, 0.16),
        perceptual_roughness: 0.9,
        ..default()
    })
}

fn plant(ctx: &mut SceneCtx, at: Vec3, lsys: &LSystem, label: String, steps: u32) -> Result<Entity, String> {
    let p = ctx.world.get_resource::<ProceduralParams>().cloned().unwrap_or_default();
    // Every tree its own seed: the chapter seed plus the number of trees planted so far.
    let planted = ctx.world.query::<&TreeSpec>().iter(ctx.world).count() as u32;
    let seed = p.seed.wrapping_add(planted.wrapping_mul(7919));
    let (mesh, segments) = build_tree(lsys, steps, p.scale, p.sides, p.jitter, seed)?;
    let mesh = ctx.mesh(mesh);
    let mat = bark(ctx);
    Ok(ctx
        .spawn((
            Mesh3d(mesh),
            MeshMaterial3d(mat),
            Transform::from_translation(at),
            TreeSpec { label, steps, segments, seed, jitter: p.jitter },
            Name::new("tree"),
        ))
        .id())
}

fn spawn_tree(ctx: &mut SceneCtx, at: Vec3) -> Entity {
    let p = ctx.world.get_resource::<ProceduralParams>().cloned().unwrap_or_default();
    let (lsys, label, steps) = match p.tree.preset() {
        Some(t) => (t.lsystem(), format!("tree {}", t.name), if p.steps == 0 { t.n } else { p.steps }),
        None => {
            let rules = ctx.world.resource::<RuleEditor>().good.clone();
            (rules, "custom tree".to_string(), if p.steps == 0 { 6 } else { p.steps })
        }
    };
    match plant(ctx, at, &lsys, label, steps) {
        Ok(e) => e,
        Err(e) => {
            toast::push(ctx.world, format!("tree not planted: {e}"));
            // Something must stand where the user clicked: an empty marker they can delete.
            ctx.spawn((Transform::from_translation(at), Visibility::default())).id()
        }
    }
}

/// A block with the wood material (a plain brown one without a renderer).
pub fn spawn_wood_block(ctx: &mut SceneCtx, at: Vec3) -> Entity {
    let p = ctx.world.get_resource::<ProceduralParams>().cloned().unwrap_or_default();
    let center = at + Vec3::new(-0.9, 0.0, -0.7);
    let mesh = ctx.mesh(Cuboid::new(1.6, 1.0, 1.0));
    let transform = Transform::from_translation(at + Vec3::Y * 0.5);
    if let Some(mut mats) = ctx.world.get_resource_mut::<Assets<wood::WoodMaterial>>() {
        let m = mats.add(wood::material(p.wood_settings(center)));
        ctx.spawn((Mesh3d(mesh), MeshMaterial3d(m), transform, WoodGrain(center))).id()
    } else {
        let m = ctx.material(StandardMaterial { base_color: Color::from(p.wood_light), ..default() });
        ctx.spawn((Mesh3d(mesh), MeshMaterial3d(m), transform, WoodGrain(center))).id()
    }
}

fn spawn_fur(ctx: &mut SceneCtx, at: Vec3) -> Entity {
    let p = ctx.world.get_resource::<ProceduralParams>().cloned().unwrap_or_default();
    let look = fur::FurLook { shells: p.fur_shells, length: p.fur_length, density: p.fur_density, color: p.fur_color.into() };
    fur::spawn_fur_ball(ctx, at + Vec3::Y * 0.8, 0.7, look, p.seed)
}

/// Turbulence textures for shaders: 2D at three scales (256², R8) and one 3D (64³, R8), made the
/// first time a plugin asks with [`noise_textures`] (about a second of work, so not at start).
#[derive(Resource, Clone)]
pub struct NoiseTextures {
    /// Scales 1, 4 and 16 (features per texture side).
    pub d2: [Handle<Image>; 3],
    pub d3: Handle<Image>,
}

/// The noise textures, made on first use.
pub fn noise_textures(world: &mut World) -> NoiseTextures {
    use bevy::image::{ImageAddressMode, ImageSampler, ImageSamplerDescriptor};
    use bevy::render::render_resource::{Extent3d, TextureDimension, TextureFormat};
    if let Some(t) = world.get_resource::<NoiseTextures>() {
        return t.clone();
    }
    let mut images = world.resource_mut::<Assets<Image>>();
    let repeat = || {
        ImageSampler::Descriptor(ImageSamplerDescriptor {
            address_mode_u: ImageAddressMode::Repeat,
            address_mode_v: ImageAddressMode::Repeat,
            address_mode_w: ImageAddressMode::Repeat,
            ..default()
        })
    };
    let mut make = |size: u32, depth: u32, data: Vec<u8>| {
        let dim = if depth > 1 { TextureDimension::D3 } else { TextureDimension::D2 };
        let mut img = Image::new(
            Extent3d { width: size, height: size, depth_or_array_layers: depth },
            dim,
            data,
            TextureFormat::R8Unorm,
            RenderAssetUsages::default(),
        );
        img.sampler = repeat();
        images.add(img)
    };
    let d2 = [1.0, 4.0, 16.0].map(|s| make(256, 1, noise::texture_2d(11, 256, s, 5)));
    let d3 = make(64, 64, noise::texture_3d(12, 64, 2.0, 4));
    let textures = NoiseTextures { d2, d3 };
    world.insert_resource(textures.clone());
    textures
}

/// Where a wooden object's grain axis is.
#[derive(Component)]
pub struct WoodGrain(pub Vec3);

fn update_wood(
    params: Res<ProceduralParams>,
    materials: Option<ResMut<Assets<wood::WoodMaterial>>>,
    woods: Query<(&WoodGrain, &MeshMaterial3d<wood::WoodMaterial>)>,
) {
    let Some(mut materials) = materials else { return };
    if !params.is_changed() {
        return;
    }
    for (grain, m) in &woods {
        if let Some(mut mat) = materials.get_mut(&m.0) {
            mat.extension.settings = params.wood_settings(grain.0);
        }
    }
}

fn build_trees_scene(ctx: &mut SceneCtx) {
    ctx.ground(2000.0);
    ctx.sun(9000.0);
    for (k, t) in tree::PRESETS.iter().enumerate() {
        let at = Vec3::new((k as f32 - 4.0) * 7.0, 0.0, 0.0);
        if let Err(e) = plant(ctx, at, &t.lsystem(), format!("tree {}", t.name), t.n) {
            error!("tree {}: {e}", t.name);
        }
    }
    for x in [-3.0, 3.0] {
        spawn_wood_block(ctx, Vec3::new(x, 0.0, 8.0));
    }
    spawn_fur(ctx, Vec3::new(0.0, 0.0, 8.5));
    ctx.set_view(crate::sandbox::camera::View {
        focus: Vec3::new(0.0, 3.5, 0.0),
        yaw: 0.0,
        pitch: 0.1,
        distance: 36.0,
    });
}

fn panel(ui: &mut bevy_egui::egui::Ui, world: &mut World) {
    use bevy_egui::egui;
    terrain_render::progress_ui(ui, world);
    ui.label("Rules (used when tree = custom):");
    let mut editor = world.resource::<RuleEditor>().clone();
    let changed = ui
        .add(egui::TextEdit::multiline(&mut editor.text).code_editor().desired_rows(6).desired_width(f32::INFINITY))
        .changed();
    let mut apply = false;
    ui.horizontal(|ui| {
        apply = ui.button("Apply").on_hover_text("parse the rules; the last good ones stay if they do not parse").clicked();
        ui.menu_button("Load preset", |ui| {
            for t in tree::PRESETS {
                if ui.button(format!("tree {}", t.name)).clicked() {
                    editor.text = t.rules_text();
                    apply = true;
                    ui.close();
                }
            }
        });
    });
    if apply {
        let _ = editor.apply();
    }
    match &editor.error {
        Some(e) => {
            ui.colored_label(egui::Color32::LIGHT_RED, e);
        }
        None => {
            ui.small(format!("{} rules parse", editor.good.rules.len()));
        }
    }
    if changed || apply {
        world.insert_resource(editor);
    }
    let selected = world.resource::<crate::sandbox::spawn::Selection>().0;
    let tree = selected.filter(|e| world.get::<TreeSpec>(*e).is_some());
    if let Some(spec) = tree.and_then(|e| world.get::<TreeSpec>(e)) {
        ui.small(format!(
            "selected: {}, n = {}, {} segments, seed {}, jitter {}",
            spec.label, spec.steps, spec.segments, spec.seed, spec.jitter
        ));
    }
    let terrain = world
        .query_filtered::<Entity, With<terrain_render::Terrain>>()
        .iter(world)
        .next();
    let mut export = None;
    ui.horizontal(|ui| {
        if let Some(e) = tree {
            if ui.button("Export tree .glb").clicked() {
                export = Some((e, "tree", [0.36, 0.25, 0.16, 1.0]));
            }
        }
        if let Some(e) = terrain {
            if ui.button("Export terrain .glb").clicked() {
                export = Some((e, "terrain", [0.3, 0.5, 0.25, 1.0]));
            }
        }
    });
    if let Some((e, what, color)) = export {
        let path = (1..)
            .map(|i| std::path::PathBuf::from("exports").join(format!("{what}-{i:04}.glb")))
            .find(|p| !p.exists())
            .expect("unbounded");
        let _ = std::fs::create_dir_all("exports");
        let msg = match export::export_entity(world, e, &path, color) {
            Ok(tris) => format!("wrote {} ({tris} triangles)", path.display()),
            Err(err) => format!("not exported: {err}"),
        };
        toast::push(world, msg);
    }
}
