//! The sandbox as a person uses it: the window's app (the egui panel, the pointer, the
//! shortcuts) with no screen, driven frame by frame through Bevy's own input, the messages
//! winit would write for a real mouse and keyboard ([`Person`]). Clicks land on the panel's
//! widgets where the panel drew them and on the 3D view where the objects are drawn; nothing
//! is asked of the world by request.
//!
//! Each test renders (lavapipe in CI) at `low`, the level a software adapter gets, with the
//! 3D view at a quarter of a 960 x 600 window.
//!
//! What "sound" means after every action: the renderer is running (no wgpu error stopped it),
//! no pipeline failed to build, no toast reported an internal error, and the sandbox camera
//! is finite and casts a ray through the middle of the view. The test process has one log sink
//! for all the tests that run beside these, so log lines are not what is checked.

use crate::harness;
use bevy::prelude::*;
use graphics_sandbox::sandbox::camera::SandboxCamera;
use graphics_sandbox::sandbox::quality::Quality;
use graphics_sandbox::sandbox::registry::Registry;
use graphics_sandbox::sandbox::spawn::{self, Selection, Spawned};
use graphics_sandbox::sandbox::synthetic_input::{Person, key_chords};
use graphics_sandbox::sandbox::toast::Toasts;
use graphics_sandbox::sandbox::ui::PanelLayout;
use graphics_sandbox::sandbox::{SandboxConfig, capture, soak};

const WINDOW: UVec2 = UVec2::new(960, 600);

/// The window's app and the person at it.
pub struct Desk {
    pub app: App,
    person: Person,
    /// Toasts seen so far (to find the new ones) and those that reported an internal error.
    toasts_seen: Vec<String>,
    internal_errors: Vec<String>,
}

impl Desk {
    /// The window's app on the `default` scene, at `low`, the 3D view at a quarter size.
    pub fn open(tag: &str) -> Self {
        let config = SandboxConfig {
            bookmarks_file: harness::temp_dir(tag).join("bookmarks.json"),
            start_quality: Quality::Low,
            start_sets: vec![harness::param_set("sandbox.render_scale=0.25")],
            ..default()
        };
        let mut app =
            capture::headless_window_app(config, false, WINDOW, graphics_sandbox::add_chapters);
        capture::step(&mut app).expect("the first frame");
        let person = Person::at_primary_window(app.world_mut()).expect("a primary window");
        let mut desk = Self {
            app,
            person,
            toasts_seen: Vec::new(),
            internal_errors: Vec::new(),
        };
        let middle = desk.view_point(0.5, 0.5);
        desk.person.move_to(desk.app.world_mut(), middle);
        desk.frames(2);
        desk
    }

    pub fn world(&mut self) -> &mut World {
        self.app.world_mut()
    }

    pub fn frame(&mut self) {
        capture::step(&mut self.app).unwrap_or_else(|e| panic!("{e}"));
        let toasts: Vec<String> = self
            .app
            .world()
            .resource::<Toasts>()
            .items
            .iter()
            .map(|(t, _)| t.clone())
            .collect();
        for t in toasts {
            if !self.toasts_seen.contains(&t) {
                let lower = t.to_lowercase();
                if lower.contains("internal error") || lower.contains("panic") {
                    self.internal_errors.push(t.clone());
                }
                self.toasts_seen.push(t);
            }
        }
    }

    pub fn frames(&mut self, n: usize) {
        for _ in 0..n {
            self.frame();
        }
    }

    /// Frames until `done`, at most `n`, with a little sleep for background work.
    pub fn frames_until(&mut self, n: usize, mut done: impl FnMut(&mut Self) -> bool) -> bool {
        for _ in 0..n {
            if done(self) {
                return true;
            }
            self.frame();
            std::thread::sleep(std::time::Duration::from_millis(2));
        }
        done(self)
    }

    /// Loads a scene and shows it until its background work is done (as the soak's warm-up).
    pub fn show(&mut self, scene: &str) {
        soak::show_until_settled(&mut self.app, scene).unwrap_or_else(|e| panic!("{e}"));
        self.frame();
    }

    /// The 3D view: the window right of the panel (the whole window with the panel hidden).
    pub fn view_rect(&self) -> Rect {
        let left = self
            .app
            .world()
            .resource::<PanelLayout>()
            .panel
            .map_or(0.0, |p| p.max.x);
        Rect::new(
            left + 8.0,
            8.0,
            WINDOW.x as f32 - 8.0,
            WINDOW.y as f32 - 8.0,
        )
    }

    /// A point of the 3D view by fractions of its width and height.
    pub fn view_point(&self, fx: f32, fy: f32) -> Vec2 {
        let r = self.view_rect();
        Vec2::new(
            r.min.x + fx * r.width().max(1.0),
            r.min.y + fy * r.height().max(1.0),
        )
    }

    pub fn move_to(&mut self, at: Vec2) {
        let person = self.person;
        person.move_to(self.world(), at);
    }

    pub fn press(&mut self, button: MouseButton) {
        let person = self.person;
        person.button(self.world(), button, true);
    }

    pub fn release(&mut self, button: MouseButton) {
        let person = self.person;
        person.button(self.world(), button, false);
    }

    /// Moves there, presses, holds a frame, releases: three frames.
    pub fn click(&mut self, at: Vec2) {
        self.move_to(at);
        self.frame();
        self.press(MouseButton::Left);
        self.frame();
        self.release(MouseButton::Left);
        self.frame();
    }

    /// Presses at `from`, moves to `to` in `steps` frames, releases.
    pub fn drag(&mut self, button: MouseButton, from: Vec2, to: Vec2, steps: usize) {
        self.move_to(from);
        self.frame();
        self.press(button);
        self.frame();
        for i in 1..=steps {
            self.move_to(from.lerp(to, i as f32 / steps as f32));
            self.frame();
        }
        self.release(button);
        self.frame();
    }

    pub fn wheel(&mut self, at: Vec2, lines: f32) {
        self.move_to(at);
        let person = self.person;
        person.wheel(self.world(), lines);
        self.frame();
    }

    /// Presses the keys of a chord together and lets them go: one frame for a single key (a
    /// quick tap), two with a modifier (held while the key goes down).
    pub fn tap(&mut self, chord: &[KeyCode]) {
        let person = self.person;
        for k in chord {
            person.key(self.world(), *k, true);
        }
        if chord.len() > 1 {
            self.frame();
        }
        for k in chord.iter().rev() {
            person.key(self.world(), *k, false);
        }
        self.frame();
    }

    /// Where the panel shows a widget now, if it does.
    pub fn widget(&self, name: &str) -> Option<Vec2> {
        self.app.world().resource::<PanelLayout>().centre(name)
    }

    /// Scrolls the panel (the wheel over it, as a person does) until the widget shows, then
    /// clicks it. Panics naming the widget if it never shows.
    pub fn click_widget(&mut self, name: &str) {
        let at = self.scroll_to(name);
        self.click(at);
    }

    fn scroll_to(&mut self, name: &str) -> Vec2 {
        let p = self.scroll_into_view(name);
        // egui eases a scroll over several frames: wait until the widget stops moving.
        let mut last = p;
        for _ in 0..60 {
            self.frame();
            match self.widget(name) {
                Some(now) if now == last => return now,
                Some(now) => last = now,
                None => return self.scroll_into_view(name),
            }
        }
        last
    }

    fn scroll_into_view(&mut self, name: &str) -> Vec2 {
        let inside = |p: Vec2| p.y > 4.0 && p.y < WINDOW.y as f32 - 4.0;
        if let Some(p) = self.widget(name).filter(|p| inside(*p)) {
            return p;
        }
        let panel = self
            .app
            .world()
            .resource::<PanelLayout>()
            .panel
            .unwrap_or_else(|| panic!("no panel to find '{name}' in"));
        let over = Vec2::new(panel.min.x + 0.5 * panel.width(), 0.5 * WINDOW.y as f32);
        // To the top, then down a few lines a frame until it shows.
        for _ in 0..3 {
            self.wheel(over, 40.0);
        }
        for _ in 0..120 {
            self.frame();
            if let Some(p) = self.widget(name).filter(|p| inside(*p)) {
                return p;
            }
            self.wheel(over, -4.0);
        }
        panic!("the panel never showed '{name}'");
    }

    /// The sandbox camera's ray through a point of the window.
    pub fn ray(&mut self, at: Vec2) -> Option<Ray3d> {
        let world = self.world();
        let mut q = world.query_filtered::<(&Camera, &GlobalTransform), With<SandboxCamera>>();
        let (camera, gt) = q.iter(world).next()?;
        camera.viewport_to_world(gt, at).ok()
    }

    /// Where a world point shows in the window, if in front of the camera.
    pub fn screen_of(&mut self, point: Vec3) -> Option<Vec2> {
        let world = self.world();
        let mut q = world.query_filtered::<(&Camera, &GlobalTransform), With<SandboxCamera>>();
        let (camera, gt) = q.iter(world).next()?;
        camera.world_to_viewport(gt, point).ok()
    }

    /// A point of the view where a click picks `entity` (a spawned root): searched around where
    /// its parts show, as a person looks for the object on screen.
    pub fn find_on_screen(&mut self, entity: Entity) -> Option<Vec2> {
        self.find_where(entity, |hit| hit.spawned_root == Some(entity))
    }

    /// A point of the view, searched around where `entity` and its parts show, whose pick
    /// satisfies `wanted`.
    pub fn find_where(
        &mut self,
        entity: Entity,
        wanted: impl Fn(&spawn::Pick) -> bool,
    ) -> Option<Vec2> {
        let mut centres = vec![];
        let mut stack = vec![entity];
        while let Some(e) = stack.pop() {
            let w = self.app.world();
            let Some(gt) = w.get::<GlobalTransform>(e) else {
                continue;
            };
            centres.push(gt.translation());
            if let Some(s) = w.get::<spawn::PickShape>(e) {
                centres.push(gt.transform_point(s.centre()));
                // A few of its boxes too (a grove's boards stand apart).
                for [a, b] in s.boxes.iter().take(8) {
                    centres.push(gt.transform_point(0.5 * (*a + *b)));
                }
            }
            if let Some(aabb) = w.get::<bevy::camera::primitives::Aabb>(e) {
                centres.push(gt.transform_point(aabb.center.into()));
            }
            if let Some(children) = w.get::<Children>(e) {
                stack.extend(children.iter());
            }
        }
        let view = self.view_rect();
        for c in centres {
            let Some(s) = self.screen_of(c) else {
                continue;
            };
            for r in [0.0f32, 4.0, 9.0, 16.0, 25.0, 36.0, 50.0] {
                for k in 0..if r == 0.0 { 1 } else { 12 } {
                    let a = k as f32 * std::f32::consts::TAU / 12.0;
                    let p = s + r * Vec2::new(a.cos(), a.sin());
                    if !view.contains(p) {
                        continue;
                    }
                    let Some(ray) = self.ray(p) else {
                        continue;
                    };
                    let hit = spawn::pick(self.world(), ray.origin, *ray.direction);
                    if hit.is_some_and(|h| wanted(&h)) {
                        return Some(p);
                    }
                }
            }
        }
        None
    }

    /// The checks after every action (see the module's comment).
    pub fn assert_sound(&mut self, what: &str) {
        let failed = capture::pipeline_errors(&self.app);
        assert!(failed.is_empty(), "{what}: pipelines failed: {failed:?}");
        assert!(
            self.internal_errors.is_empty(),
            "{what}: internal errors: {:?}",
            self.internal_errors
        );
        let world = self.app.world_mut();
        let mut q = world.query_filtered::<&GlobalTransform, With<SandboxCamera>>();
        let gt = *q.iter(world).next().expect("the sandbox camera");
        assert!(
            gt.translation().is_finite() && gt.rotation().is_finite(),
            "{what}: the camera is at {gt:?}"
        );
        let middle = self.view_point(0.5, 0.5);
        let ray = self.ray(middle);
        assert!(
            ray.is_some_and(|r| r.origin.is_finite() && r.direction.is_finite()),
            "{what}: no ray through the middle of the view: {ray:?}"
        );
    }

    /// What the view shows now (the scaled image the panel paints), as a PNG at `path`: for
    /// looking at what a failed step saw.
    pub fn snapshot(&mut self, path: &std::path::Path) {
        // Read back, not `Screenshot`: a screenshot of the scaled view's image (which egui
        // also samples) came back black here though the image held the scene.
        let view = self
            .app
            .world()
            .get_resource::<graphics_sandbox::sandbox::render_scale::ScaledView>()
            .and_then(|v| v.image.clone().map(|i| (i, v.size)));
        if let Some((image, size)) = view {
            let bytes =
                harness::read_texture(&mut self.app, image, size.x as usize * 4, size.y as usize);
            if let Some(rgba) = ::image::RgbaImage::from_raw(size.x, size.y, bytes) {
                let _ = capture::write_png(&rgba, path);
                println!("the view is in {}", path.display());
            }
        }
    }

    /// Panics with `message`, first saving what the view shows beside the test's files.
    pub fn fail(&mut self, tag: &str, message: String) -> ! {
        let path = std::env::temp_dir().join(format!("sandbox-interaction-{tag}.png"));
        self.snapshot(&path);
        panic!("{message} (the view: {})", path.display());
    }

    pub fn spawned(&mut self, kind: &str) -> Vec<Entity> {
        let world = self.world();
        let mut q = world.query::<(Entity, &Spawned)>();
        let mut v: Vec<Entity> = q
            .iter(world)
            .filter(|(_, s)| s.kind == kind)
            .map(|(e, _)| e)
            .collect();
        v.sort();
        v
    }

    pub fn selection(&self) -> Option<Entity> {
        self.app.world().resource::<Selection>().0
    }
}

/// The GPU lock and a desk, or `None` where there is no adapter (see
/// [`harness::gpu_or_skip`]).
fn gpu_desk(test: &str) -> Option<(harness::GpuGuard, Desk)> {
    if !harness::gpu_or_skip(test) {
        return None;
    }
    let guard = harness::gpu_lock();
    Some((guard, Desk::open(test)))
}

/// Every key chord the help overlay lists for the chapters that are on.
fn listed_chords(app: &App) -> Vec<(String, Vec<KeyCode>)> {
    let r = app.world().resource::<Registry>();
    r.shortcuts
        .iter()
        .filter(|s| r.is_enabled(s.group))
        .flat_map(|s| {
            key_chords(s.keys)
                .into_iter()
                .map(|c| (s.keys.to_string(), c))
        })
        .collect()
}

/// A 3 x 3 grid of clicks over the view, a left, right and middle drag, the wheel both ways.
fn pointer_round(desk: &mut Desk, what: &str) {
    for fy in [0.2, 0.5, 0.8] {
        for fx in [0.15, 0.5, 0.85] {
            let p = desk.view_point(fx, fy);
            desk.click(p);
        }
    }
    desk.assert_sound(&format!("{what}: after the clicks"));
    for (button, from, to) in [
        (MouseButton::Left, (0.3, 0.6), (0.7, 0.4)),
        (MouseButton::Right, (0.6, 0.5), (0.4, 0.55)),
        (MouseButton::Middle, (0.5, 0.5), (0.55, 0.45)),
    ] {
        let (a, b) = (desk.view_point(from.0, from.1), desk.view_point(to.0, to.1));
        desk.drag(button, a, b, 3);
    }
    let middle = desk.view_point(0.5, 0.5);
    desk.wheel(middle, 2.0);
    desk.wheel(middle, -2.0);
    desk.assert_sound(&format!("{what}: after the drags and the wheel"));
}

/// Every listed chord pressed twice (so toggles end as they began); the shader reload (R)
/// only where `reload` says, since it rebuilds every pipeline. F12 is left out: it saves a
/// screenshot file of the window into `screenshots/` each time.
fn key_round(desk: &mut Desk, what: &str, reload: bool) -> usize {
    let chords = listed_chords(&desk.app);
    let mut pressed = 0;
    for (keys, chord) in &chords {
        if (chord == &[KeyCode::KeyR] && !reload) || chord == &[KeyCode::F12] {
            continue;
        }
        for _ in 0..2 {
            desk.tap(chord);
        }
        desk.assert_sound(&format!("{what}: after {chord:?} ({keys})"));
        if std::env::var_os("SANDBOX_INTERACTION_VERBOSE").is_some() {
            println!("{what}: pressed {chord:?} ({keys})");
        }
        pressed += 1;
    }
    pressed
}

/// Every scene the sandbox lists: a grid of clicks, three drags, the wheel and every key the
/// help overlay lists, then the scene's own chapter switched off and on again from its panel
/// checkbox, and the clicks again.
#[test]
#[ignore = "long: every scene driven by pointer and keys, about 3 minutes on lavapipe"]
fn every_scene_takes_clicks_drags_the_wheel_and_every_listed_key() {
    let Some((_g, mut desk)) =
        gpu_desk("every_scene_takes_clicks_drags_the_wheel_and_every_listed_key")
    else {
        return;
    };
    // The terrain LoD's field at 1025 samples a side, not 4097: the same code, less waiting.
    graphics_sandbox::sandbox::apply_assignment(desk.world(), "detail.terrain_k=10").ok();
    let only = std::env::var("SANDBOX_INTERACTION_SCENES").ok();
    let scenes: Vec<(&'static str, &'static str)> = desk
        .app
        .world()
        .resource::<Registry>()
        .scenes
        .iter()
        .map(|s| (s.name, s.group))
        .filter(|(n, _)| only.as_ref().is_none_or(|o| o.split(',').any(|x| x == *n)))
        .collect();
    assert!(scenes.len() >= 20 || only.is_some(), "{scenes:?}");
    let chords = listed_chords(&desk.app);
    for expected in [
        KeyCode::F1,
        KeyCode::Tab,
        KeyCode::Escape,
        KeyCode::Delete,
        KeyCode::KeyC,
    ] {
        assert!(
            chords.iter().any(|(_, c)| c == &[expected]),
            "the help overlay's keys read as chords: {expected:?} missing from {chords:?}"
        );
    }
    let started = std::time::Instant::now();
    for (i, (scene, group)) in scenes.iter().enumerate() {
        println!("{:6.1} s: scene {scene}", started.elapsed().as_secs_f32());
        desk.show(scene);
        assert_eq!(
            desk.app
                .world()
                .resource::<graphics_sandbox::sandbox::scene::CurrentScene>()
                .0,
            *scene
        );
        desk.assert_sound(scene);
        pointer_round(&mut desk, scene);
        let keys = key_round(&mut desk, scene, i == 0);
        assert!(keys >= 5, "{scene}: only {keys} chords pressed");
        let toggleable = desk
            .app
            .world()
            .resource::<Registry>()
            .group(group)
            .is_some_and(|g| g.toggleable);
        if toggleable {
            for on in [false, true] {
                desk.click_widget(&format!("chapter:{group}"));
                desk.frame();
                assert_eq!(
                    desk.app.world().resource::<Registry>().is_enabled(group),
                    on,
                    "{scene}: the {group} checkbox"
                );
                pointer_round(&mut desk, &format!("{scene}, {group} switched {on}"));
            }
        }
    }
}

/// Every palette item (read from the palette, so items added later are covered): picked in
/// the panel, placed by a click in the view, a second placed, each selected by a click on it,
/// dragged, then one deleted with the panel's Delete and the other with the Delete key.
#[test]
fn every_palette_item_places_selects_drags_and_deletes_by_pointer() {
    let Some((_g, mut desk)) =
        gpu_desk("every_palette_item_places_selects_drags_and_deletes_by_pointer")
    else {
        return;
    };
    desk.show("empty");
    // A school's own basin is 16 x 12 m by default: two would lie over each other here. The
    // walker walks on the spot, so that where a drag leaves it is where it stays.
    #[cfg(feature = "animation")]
    for set in [
        "animation.basin_x=3",
        "animation.basin_z=3",
        "animation.root_motion=false",
    ] {
        graphics_sandbox::sandbox::apply_assignment(desk.world(), set).unwrap();
    }
    let items: Vec<&'static str> = {
        let r = desk.app.world().resource::<Registry>();
        r.spawnables
            .iter()
            .filter(|s| r.is_enabled(s.group))
            .map(|s| s.id)
            .collect()
    };
    assert!(items.len() >= 18, "{items:?}");
    let spots = [desk.view_point(0.3, 0.62), desk.view_point(0.72, 0.62)];
    for id in items {
        assert!(desk.spawned(id).is_empty(), "{id}: left from before");
        desk.click_widget(&format!("palette:{id}"));
        assert_eq!(
            desk.app
                .world()
                .resource::<graphics_sandbox::sandbox::spawn::Palette>()
                .armed,
            Some(id),
            "{id}: the palette item arms"
        );
        for (n, spot) in spots.iter().enumerate() {
            desk.click(*spot);
            let placed = desk.frames_until(10, |d| d.spawned(id).len() == n + 1);
            assert!(
                placed,
                "{id}: click {} placed {:?}",
                n + 1,
                desk.spawned(id)
            );
        }
        desk.tap(&[KeyCode::Escape]);
        desk.assert_sound(&format!("{id}: placed twice"));
        let both = desk.spawned(id);
        for (k, &e) in both.iter().enumerate() {
            // Trees grow in the background: wait until the object can be seen to click it.
            let mut at = None;
            desk.frames_until(600, |d| {
                at = d.find_on_screen(e);
                at.is_some()
            });
            let Some(at) = at else {
                desk.fail(id, format!("{id} #{k}: nowhere on screen to click"));
            };
            desk.click(at);
            assert_eq!(desk.selection(), Some(e), "{id} #{k}: a click selects it");
            let before = desk.app.world().get::<Transform>(e).unwrap().translation;
            let to = at + Vec2::new(if k == 0 { -40.0 } else { 40.0 }, 12.0);
            desk.drag(MouseButton::Left, at, to, 4);
            let after = desk.app.world().get::<Transform>(e).unwrap().translation;
            assert!(
                Vec2::new(after.x - before.x, after.z - before.z).length() > 0.05,
                "{id} #{k}: the drag moved it from {before} to {after}"
            );
            assert_eq!(desk.selection(), Some(e), "{id} #{k}: still selected");
            // It stays where the drag left it (its chapter's systems take the move, rather
            // than putting it back).
            desk.frames(4);
            let later = desk.app.world().get::<Transform>(e).unwrap().translation;
            assert!(
                later.distance(after) < 0.05,
                "{id} #{k}: dropped at {after}, {later} four frames on"
            );
            #[cfg(feature = "animation")]
            if let Some(school) = desk
                .app
                .world()
                .get::<graphics_sandbox::animation::school::FishSchool>(e)
            {
                assert!(
                    school.centre.distance(Vec2::new(later.x, later.z)) < 1e-3,
                    "{id} #{k}: the fish swim where the basin was dropped: {} for {later}",
                    school.centre
                );
            }
            desk.assert_sound(&format!("{id} #{k}: selected and dragged"));
        }
        // The first by the panel's Delete, the second by the Delete key, each selected first.
        for (k, &e) in both.iter().enumerate() {
            let at = desk
                .find_on_screen(e)
                .unwrap_or_else(|| panic!("{id} #{k}: lost from the screen after the drag"));
            desk.click(at);
            assert_eq!(desk.selection(), Some(e), "{id} #{k}: selected again");
            if k == 0 {
                desk.click_widget("delete");
            } else {
                desk.tap(&[KeyCode::Delete]);
            }
            desk.frame();
            assert!(
                desk.app.world().get_entity(e).is_err(),
                "{id} #{k}: deleted"
            );
        }
        assert!(desk.spawned(id).is_empty(), "{id}: all gone");
        desk.assert_sound(&format!("{id}: deleted"));
    }
}

/// The chapter's own pointer tools do what the README says: a click on the pool splashes the
/// water, a drag on the caves with a tool digs, the cursor over the basin is the fish's
/// predator, a drag in the die scene tilts the box, and a drag on the turntable model spins it.
#[test]
fn the_scenes_pointer_tools_splash_dig_chase_tilt_and_spin() {
    let Some((_g, mut desk)) = gpu_desk("the_scenes_pointer_tools_splash_dig_chase_tilt_and_spin")
    else {
        return;
    };
    #[cfg(feature = "water")]
    {
        use graphics_sandbox::water::{WaterSplash, WaterSurface};
        #[derive(Resource, Default)]
        struct Splashes(Vec<Vec3>);
        fn count(mut seen: MessageReader<WaterSplash>, mut all: ResMut<Splashes>) {
            all.0.extend(seen.read().map(|s| s.at));
        }
        desk.app
            .init_resource::<Splashes>()
            .add_systems(Last, count);
        // Nothing else splashes: the pool's fountain is chapter 13's.
        desk.world()
            .resource_mut::<Registry>()
            .set_enabled("particles", false);
        desk.show("pool");
        desk.world().resource_mut::<Splashes>().0.clear();
        let centre = desk.app.world().resource::<WaterSurface>().centre;
        let target = centre + Vec3::new(0.8, 0.0, 0.5);
        let at = desk.screen_of(target).expect("the pool in view");
        let mut before = 0.0f32;
        for _ in 0..10 {
            desk.frame();
            before = before.max(
                desk.app
                    .world()
                    .resource::<WaterSurface>()
                    .height_at(target.x, target.z)
                    .abs(),
            );
        }
        assert!(
            desk.app.world().resource::<Splashes>().0.is_empty(),
            "no splash before the click"
        );
        desk.click(at);
        let near = |d: &Desk| {
            d.app
                .world()
                .resource::<Splashes>()
                .0
                .iter()
                .any(|p| p.distance(target) < 0.3)
        };
        assert!(
            near(&desk),
            "a click on the water splashes it where it was clicked: {:?}",
            desk.app.world().resource::<Splashes>().0
        );
        // And the water moves there, far more than the scene's own opening splash moved it.
        let height = |d: &Desk| {
            d.app
                .world()
                .resource::<WaterSurface>()
                .height_at(target.x, target.z)
                .abs()
        };
        let mut after = 0.0f32;
        for _ in 0..30 {
            desk.frame();
            after = after.max(height(&desk));
        }
        assert!(
            after > 2.0 * before + 1e-3,
            "the splash reaches the water's heights: {after} after the click, {before} before"
        );
        desk.world()
            .resource_mut::<Registry>()
            .set_enabled("particles", true);
    }
    #[cfg(feature = "voxels")]
    {
        use graphics_sandbox::voxels::world::VoxelWorld;
        desk.show("caves");
        // T once: off to add.
        desk.tap(&[KeyCode::KeyT]);
        let strokes = desk.app.world().resource::<VoxelWorld>().undo.len();
        let (a, b) = (desk.view_point(0.45, 0.6), desk.view_point(0.55, 0.62));
        desk.move_to(a);
        desk.frame();
        desk.press(MouseButton::Left);
        for i in 0..12 {
            desk.move_to(a.lerp(b, i as f32 / 11.0));
            desk.frame();
        }
        desk.release(MouseButton::Left);
        let dug = desk.frames_until(200, |d| {
            d.app.world().resource::<VoxelWorld>().undo.len() > strokes
        });
        assert!(dug, "a drag with the add tool is a stroke on the terrain");
        desk.tap(&[KeyCode::KeyT]);
        desk.tap(&[KeyCode::KeyT]);
        desk.tap(&[KeyCode::KeyT]);
    }
    #[cfg(feature = "animation")]
    {
        use graphics_sandbox::animation::school::{FishPredator, FishSchool};
        desk.show("fish");
        let basin = {
            let w = desk.world();
            let mut q = w.query::<&FishSchool>();
            let s = q.iter(w).next().expect("a school");
            Vec3::new(s.centre.x, s.depth, s.centre.y)
        };
        let at = desk.screen_of(basin).expect("the basin in view");
        desk.move_to(at);
        desk.frames(2);
        let p = desk.app.world().resource::<FishPredator>().at;
        assert!(
            p.is_some_and(|p| p.distance(basin) < 1.0),
            "the cursor over the basin's middle is the predator: {p:?}"
        );
    }
    #[cfg(feature = "particles")]
    {
        use graphics_sandbox::particles::die_world::DieInBox;
        desk.show("die");
        let tilt = |d: &mut Desk| {
            let w = d.world();
            let mut q = w.query::<&DieInBox>();
            q.iter(w).next().expect("the die's box").tilt
        };
        let before = tilt(&mut desk);
        let (a, b) = (desk.view_point(0.5, 0.5), desk.view_point(0.62, 0.4));
        desk.drag(MouseButton::Left, a, b, 5);
        let after = tilt(&mut desk);
        assert!(
            after.distance(before) > 0.01,
            "a left drag tilts the box: {before} to {after}"
        );
    }
    #[cfg(feature = "intro")]
    {
        use graphics_sandbox::intro::Turntable;
        desk.show("intro");
        graphics_sandbox::sandbox::apply_assignment(desk.world(), "intro.spin=0").unwrap();
        desk.frame();
        let model = {
            let w = desk.world();
            let mut q = w.query_filtered::<Entity, With<Turntable>>();
            q.iter(w).next().expect("the turntable model")
        };
        let rotation = |d: &Desk| d.app.world().get::<Transform>(model).unwrap().rotation;
        let before = rotation(&desk);
        let at = desk
            .find_where(model, |hit| hit.entity == model)
            .expect("the model in view");
        desk.drag(MouseButton::Left, at, at + Vec2::new(50.0, 10.0), 5);
        let after = rotation(&desk);
        assert!(
            before.angle_between(after) > 0.05,
            "a drag on the model spins it: {before} to {after}"
        );
    }
    desk.assert_sound("the pointer tools");
}

/// Every chapter switched off and on from its panel checkbox in the world scene, where every
/// chapter has its part, with a round of clicks after each.
#[cfg(all(
    feature = "procedural",
    feature = "voxels",
    feature = "water",
    feature = "efficient",
    feature = "animation",
    feature = "particles",
    feature = "sky"
))]
#[test]
#[ignore = "long: every chapter switched off and on in the world, over a minute on lavapipe"]
fn every_chapter_switches_off_and_on_from_its_checkbox_in_the_world() {
    let Some((_g, mut desk)) =
        gpu_desk("every_chapter_switches_off_and_on_from_its_checkbox_in_the_world")
    else {
        return;
    };
    desk.show("world");
    let chapters: Vec<&'static str> = {
        let r = desk.app.world().resource::<Registry>();
        r.groups
            .iter()
            .filter(|g| g.toggleable)
            .map(|g| g.id)
            .collect()
    };
    assert!(chapters.len() >= 11, "{chapters:?}");
    for id in chapters {
        let was = desk.app.world().resource::<Registry>().is_enabled(id);
        for on in [!was, was] {
            desk.click_widget(&format!("chapter:{id}"));
            desk.frame();
            assert_eq!(
                desk.app.world().resource::<Registry>().is_enabled(id),
                on,
                "the {id} checkbox"
            );
            let p = desk.view_point(0.5, 0.55);
            desk.click(p);
            desk.assert_sound(&format!("world, {id} switched {on}"));
        }
    }
}
