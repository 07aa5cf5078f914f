//! The sandbox core every chapter plugs into.
//!
//! [`SandboxPlugin`] runs under `MinimalPlugins` (for tests) as well as under `DefaultPlugins`:
//! the registry, parameters, scenes, spawning, selection, the camera rig and bookmarks are all
//! plain ECS. The window-only parts (egui panel, mouse interaction, F12, hot reload) are added by
//! [`window::SandboxWindowPlugin`]; the headless capture by [`capture`].

/// `Material` for geometry a chapter's shader builds itself (vertex pulling, particles, quads):
/// one WGSL file for both stages, no prepass or shadows, only the listed mesh attributes, and
/// the given cull mode (`None` draws both faces).
#[macro_export]
macro_rules! shader_material {
    ($ty:ty, $shader:expr, $alpha:expr, $cull:expr, [$($attr:expr => $loc:expr),+ $(,)?]) => {
        $crate::shader_material!($ty, $shader, $alpha, $cull, [$($attr => $loc),+], []);
    };
    // The attributes after the first list are bound where the mesh has them (Bevy's mesh
    // pipeline then defines their shader defs, `VERTEX_COLORS` for the colour).
    ($ty:ty, $shader:expr, $alpha:expr, $cull:expr, [$($attr:expr => $loc:expr),+ $(,)?], [$($opt:expr => $oloc:expr),* $(,)?]) => {
        impl bevy::pbr::Material for $ty {
            fn vertex_shader() -> bevy::shader::ShaderRef {
                $shader.into()
            }
            fn fragment_shader() -> bevy::shader::ShaderRef {
                $shader.into()
            }
            fn alpha_mode(&self) -> bevy::prelude::AlphaMode {
                $alpha
            }
            fn enable_prepass() -> bool {
                false
            }
            fn enable_shadows() -> bool {
                false
            }
            fn specialize(
                _pipeline: &bevy::pbr::MaterialPipeline,
                descriptor: &mut bevy::render::render_resource::RenderPipelineDescriptor,
                layout: &bevy::mesh::MeshVertexBufferLayoutRef,
                _key: bevy::pbr::MaterialPipelineKey<Self>,
            ) -> Result<(), bevy::render::render_resource::SpecializedMeshPipelineError> {
                #[allow(unused_mut)]
                let mut attributes = vec![$($attr.at_shader_location($loc)),+];
                $(
                    if layout.0.contains($opt) {
                        attributes.push($opt.at_shader_location($oloc));
                    }
                )*
                descriptor.vertex.buffers = vec![layout.0.get_layout(&attributes)?];
                descriptor.primitive.cull_mode = $cull;
                Ok(())
            }
        }
    };
}

/// Marks a mesh that only its own draw renders (instanced or vertex-pulled geometry): passes
/// that draw every mesh, such as the core's G-buffer ([`lighting`]), leave it out.
#[derive(
    Component, Clone, Copy, Default, Debug, bevy::render::extract_component::ExtractComponent,
)]
pub struct ForwardOnly;

/// Marks an object that another chapter may stand in for when it is far away (chapter 13 draws
/// far L-system trees as billboards of their own portraits). The owner of the object adds it; the
/// chapter that makes impostors looks for it, so neither names the other.
#[derive(Component, Clone, Copy, Default, Debug)]
pub struct ImpostorCandidate;

pub mod app;
pub mod background;
pub mod bench;
pub mod bookmarks;
pub mod camera;
pub mod camera_span;
pub mod capture;
pub mod cli;
pub mod clock;
pub mod diagnostics;
pub mod fullscreen_pass;
pub mod glb;
pub mod gpu;
pub mod gpu_job;
pub mod ground;
pub mod heightfield;
pub mod input;
pub mod lighting;
pub mod mesh_pass;
pub mod models;
pub mod panic_exit;
pub mod params;
pub mod pick;
pub mod placement;
pub mod quality;
pub mod random;
pub mod registry;
pub mod render_scale;
pub mod scene;
pub mod shader_library;
pub mod shaders;
pub mod shadow_span;
pub mod skeletons;
pub mod soak;
pub mod spawn;
pub mod synthetic_input;
pub mod toast;
pub mod tree_handoff;
pub mod ui;
pub mod window;
pub mod world_scene;

use bevy::prelude::*;
use bevy::render::RenderApp;
pub use heightfield::{HeightField, HeightFields, Splash};
pub use params::{Help, ParamRange};
pub use registry::{
    BenchCase, ChapterBuilder, ChapterSystems, Registry, SandboxAppExt, SceneDef, SpawnableDef,
    chapter_enabled,
};
pub use scene::{HiddenBy, LoadScene, OwnedBy, SceneCtx, set_hidden};

/// The id of the core's own settings group (`--set sandbox.fov=60`).
pub const CORE_GROUP: &str = "sandbox";

/// The core's own knobs.
#[derive(Resource, Reflect, Clone, Debug)]
pub struct SandboxParams {
    #[reflect(@ParamRange::new(20.0, 100.0), @Help("vertical field of view, degrees"))]
    pub fov: f32,
    #[reflect(@ParamRange::new(0.0, 1.0), @Help("camera easing: 0 snaps, 1 glides"))]
    pub camera_smoothing: f32,
    #[reflect(@ParamRange::new(0.1, 5.0), @Help("mouse sensitivity for orbit and look"))]
    pub mouse_sensitivity: f32,
    #[reflect(@ParamRange::new(0.5, 100.0), @Help("fly speed, units per second (Shift: x4)"))]
    pub fly_speed: f32,
    #[reflect(@ParamRange::new(2.0, 90.0), @Help("sun elevation above the horizon, degrees"))]
    pub sun_elevation: f32,
    #[reflect(@ParamRange::new(-180.0, 180.0), @Help("sun azimuth, degrees from north, clockwise: 90 is east (+x), 180 south (+z)"))]
    pub sun_azimuth: f32,
    #[reflect(@Help("quality preset: auto (low on a software adapter, high on a discrete GPU), low, medium or high; sets every chapter's knobs except those given with --set"))]
    pub quality: quality::Quality,
    #[reflect(@ParamRange::new(0.25, 1.0), @Help("render the 3D view at this fraction of the window (or image) size and scale it up"))]
    pub render_scale: f32,
    #[reflect(@Help("4x multisampling of the 3D view"))]
    pub msaa: bool,
    #[reflect(@Help("shadows from the sun"))]
    pub shadows: bool,
    #[reflect(@Help("grid lines on the ground"))]
    pub grid: bool,
    #[reflect(@Help("distance fog towards the sky colour"))]
    pub fog: bool,
    #[reflect(@ParamRange::new(0.0, 200.0), @Help("world scene: forest trees nearer than this (m) are drawn as chapter 4's L-system meshes (0: none)"))]
    pub tree_near: f32,
    #[reflect(@ParamRange::new(0.0, 1000.0), @Help("world scene: forest trees this far (m) and further are drawn as chapter 13's impostors (0: none)"))]
    pub tree_far: f32,
}

impl Default for SandboxParams {
    fn default() -> Self {
        Self {
            fov: 50.0,
            camera_smoothing: 0.5,
            mouse_sensitivity: 1.0,
            fly_speed: 8.0,
            sun_elevation: 40.0,
            sun_azimuth: 145.0,
            quality: quality::Quality::Auto,
            render_scale: 1.0,
            msaa: true,
            shadows: true,
            grid: true,
            fog: true,
            tree_near: 25.0,
            tree_far: 120.0,
        }
    }
}

impl SandboxParams {
    /// Easing rate in 1/s for the camera: smoothing 0 snaps, 1 glides slowly.
    pub fn camera_smoothing_rate(&self) -> f32 {
        if self.camera_smoothing <= 0.0 {
            0.0
        } else {
            // 0.5 gives a rate of 12/s (about 80 ms to go two thirds of the way).
            60.0 * (1.0 - self.camera_smoothing).powf(2.3) + 2.0
        }
    }
}

/// The sky colour, also the fog colour.
pub const SKY: Color = Color::srgb(0.62, 0.75, 0.90);

/// Systems of the core, for ordering chapter systems against them.
#[derive(SystemSet, Debug, Clone, PartialEq, Eq, Hash)]
pub enum SandboxSystems {
    /// Scene loads and spawn requests are applied.
    Requests,
    /// The camera rig is moved.
    Camera,
}

/// Where the bookmarks live and what the app starts with.
#[derive(Resource, Clone, Debug)]
pub struct SandboxConfig {
    pub bookmarks_file: std::path::PathBuf,
    pub start_scene: String,
    /// Parameter values applied once the start scene is built (`--set`).
    pub start_sets: Vec<params::ParamSet>,
    /// The view the camera starts from (`--bookmark`).
    pub start_bookmark: Option<bookmarks::Bookmark>,
    /// A model file to open once started (`--model`); see [`OpenModel`].
    pub start_model: Option<std::path::PathBuf>,
    /// What `sandbox.quality` starts as, before `--set`: the window and the command line start
    /// from `auto`; code and tests from `high`, which is every chapter's defaults.
    pub start_quality: quality::Quality,
}

/// Asks whichever chapter shows models to open a glTF, GLB or OBJ file. Sent by `--model FILE`
/// and by dropping a file on the window; [`models`] hands it to the enabled chapter whose
/// registered handler claims it most strongly.
#[derive(Message, Debug, Clone)]
pub struct OpenModel(pub std::path::PathBuf);

/// Model files the sandbox offers to open.
pub const MODEL_EXTENSIONS: [&str; 3] = ["gltf", "glb", "obj"];

impl Default for SandboxConfig {
    fn default() -> Self {
        Self {
            bookmarks_file: bookmarks::DEFAULT_FILE.into(),
            start_scene: "default".into(),
            start_sets: Vec::new(),
            start_bookmark: None,
            start_model: None,
            start_quality: quality::Quality::High,
        }
    }
}

/// Background work in progress, by chapter id (terrain generation, meshing). Headless captures
/// wait until it is empty, so a picture never shows a half-built world.
#[derive(Resource, Default, Debug)]
pub struct Busy(pub std::collections::HashSet<&'static str>);

/// Problems found while applying the start configuration (kept for headless runs and tests).
#[derive(Resource, Default, Debug)]
pub struct StartupErrors(pub Vec<String>);

/// The core. Add it before any chapter plugin.
#[derive(Default)]
pub struct SandboxPlugin {
    pub config: SandboxConfig,
}

impl Plugin for SandboxPlugin {
    fn build(&self, app: &mut App) {
        let mut core = app
            .add_core_group(
                CORE_GROUP,
                "Sandbox",
                "camera, sun, ground and the scene itself",
            )
            .params::<SandboxParams>()
            .quality("render_scale", ["0.4", "0.75", "1"])
            .quality("msaa", ["false", "true", "true"])
            .quality("shadows", ["false", "true", "true"])
            .quality("tree_near", ["12", "20", "25"])
            .quality("tree_far", ["60", "90", "120"]);
        for (name, about, build) in scene::core_scenes() {
            core = core.scene(name, about, build);
        }
        for (name, about, view) in world_scene::views() {
            core = core.view("world", name, about, view);
        }
        // `sandbox bench world`: the world from each of its views, the sunset's at sunset.
        for (name, about, _) in world_scene::views() {
            let sets: &[&str] = if name == "world_sunset" {
                &["sky.time=19.5", "sky.time_lapse=false"]
            } else {
                &[]
            };
            core = core.bench_case(BenchCase::new(name, about, "world", sets).view(name));
        }
        for (id, label, spawn) in spawn::core_spawnables() {
            core = core.spawnable(id, label, spawn);
        }
        core.bench_case(BenchCase::new(
            "default",
            "the default scene",
            "default",
            &[],
        ))
        .bench_case(BenchCase::new("empty", "ground and sun only", "empty", &[]))
        .shortcut("F1", "show or hide this help")
        .shortcut("F12", "save a screenshot (the path is shown)")
        .shortcut("R", "reload all shaders from shaders/")
        .shortcut("C", "switch camera: orbit / fly")
        .shortcut("Left or right drag", "orbit (orbit mode)")
        .shortcut("Middle drag", "pan (orbit mode)")
        .shortcut("Wheel", "zoom (orbit) / move forward (fly)")
        .shortcut(
            "Right drag + WASD, Q/E",
            "fly: look, move, down/up (Shift: faster)",
        )
        .shortcut(
            "Click",
            "select a spawned object, or place the armed palette item",
        )
        .shortcut("Drag a selected object", "move it over the ground")
        .shortcut("Delete", "delete the selected object")
        .shortcut("Esc", "disarm the palette, clear the selection")
        .shortcut("Tab", "hide or show the side panel");

        app.add_plugins(gpu_job::ChapterSwitchesPlugin);
        app.insert_resource(self.config.clone())
            .insert_resource(bookmarks::Bookmarks::load_or_report(
                &self.config.bookmarks_file,
            ))
            .init_resource::<scene::CurrentScene>()
            .init_resource::<spawn::Selection>()
            .init_resource::<spawn::Palette>()
            .init_resource::<input::PointerState>()
            .init_resource::<toast::Toasts>()
            .init_resource::<Busy>()
            .init_resource::<camera::MsaaOff>()
            .init_resource::<models::PendingClaims>()
            .init_resource::<diagnostics::FrameCounters>()
            .init_resource::<skeletons::TreeSkeletons>()
            .init_resource::<tree_handoff::TreeHandOff>()
            .add_systems(PreUpdate, tree_handoff::begin_frame)
            .insert_resource(ClearColor(SKY))
            .add_message::<LoadScene>()
            .add_message::<spawn::SpawnRequest>()
            .add_message::<OpenModel>()
            .add_message::<heightfield::Splash>()
            .init_resource::<heightfield::HeightFields>()
            .init_resource::<placement::Sites>()
            .add_systems(
                PostUpdate,
                (
                    placement::stand_on_ground.before(bevy::transform::TransformSystems::Propagate),
                    scene::apply_visibility
                        .before(bevy::camera::visibility::VisibilitySystems::VisibilityPropagate),
                ),
            )
            .configure_sets(
                Update,
                (SandboxSystems::Requests, SandboxSystems::Camera).chain(),
            )
            .add_systems(Startup, (camera::spawn_camera, load_start_scene).chain())
            .add_systems(
                Update,
                (
                    (
                        scene::handle_load_requests,
                        spawn::handle_spawn_requests,
                        spawn::prune_selection,
                    )
                        .chain()
                        .in_set(SandboxSystems::Requests),
                    quality::follow_setting.before(SandboxSystems::Requests),
                    ground::apply_sandbox_params,
                    ground::fog_follows_the_clear_colour,
                    toast::expire,
                    heightfield::follow_chapter_switches,
                    open_dropped_files
                        .before(SandboxSystems::Requests)
                        .run_if(resource_exists::<Messages<bevy::window::FileDragAndDrop>>),
                    (models::weigh_claims, models::open_claimed)
                        .chain()
                        .before(SandboxSystems::Requests)
                        .after(open_dropped_files),
                ),
            )
            .add_systems(
                Update,
                (
                    camera::drive_camera.run_if(input::has_pointer_input),
                    camera::apply_rig,
                    camera::apply_msaa,
                )
                    .chain()
                    .in_set(SandboxSystems::Camera),
            );

        app.add_plugins(lighting::LightingPlugin);
        if app.get_sub_app(RenderApp).is_some() {
            app.add_plugins((
                ground::GroundMaterialPlugin,
                diagnostics::SandboxDiagnosticsPlugin,
                shadow_span::ShadowSpanPlugin,
                camera_span::CameraSpanPlugin,
            ));
            app.add_plugins(shader_library::ShaderLibraryPlugin);
        }
    }
}

fn load_start_scene(world: &mut World) {
    let config = world.resource::<SandboxConfig>().clone();
    let mut errors = Vec::new();
    world.resource_mut::<SandboxParams>().quality = config.start_quality;
    // Parameters first: scene builders read them (which model, how many, what colour).
    for set in &config.start_sets {
        if let Err(e) = apply_param(world, set) {
            errors.push(format!("{set}: {e}"));
        }
    }
    // Then the quality level (`sandbox.quality` may be among them), skipping what they set.
    quality::apply(world);
    if let Err(e) = scene::load_scene(world, &config.start_scene) {
        errors.push(e);
        let _ = scene::load_scene(world, "default");
    }
    // And again after: a scene may set a chapter's parameters for its look (the `toon` scene
    // turns toon shading on), and what the command line says wins.
    for set in &config.start_sets {
        let _ = apply_param(world, set);
    }
    if let Some(b) = config.start_bookmark {
        let mut rigs = world.query::<&mut camera::CameraRig>();
        for mut rig in rigs.iter_mut(world) {
            rig.snap_to(b.view);
            rig.mode = b.mode;
        }
    }
    if let Some(path) = config.start_model {
        world.write_message(OpenModel(path));
    }
    for e in &errors {
        error!("{e}");
    }
    world.insert_resource(StartupErrors(errors));
}

/// A file dropped on the window is opened as a model, if it looks like one.
fn open_dropped_files(
    mut drops: MessageReader<bevy::window::FileDragAndDrop>,
    mut open: MessageWriter<OpenModel>,
    mut toasts: ResMut<toast::Toasts>,
) {
    for d in drops.read() {
        if let bevy::window::FileDragAndDrop::DroppedFile { path_buf, .. } = d {
            match cli::check_model(path_buf) {
                Ok(()) => {
                    open.write(OpenModel(path_buf.clone()));
                }
                Err(e) => toasts.items.push((e.replace("--model: ", ""), 6.0)),
            }
        }
    }
}

/// Applies `group.param=value` written as text (a scene setting another chapter's parameter
/// through the registry, as `--set` does); the error names what was wrong.
pub fn apply_assignment(world: &mut World, text: &str) -> Result<(), String> {
    let a = params::Assignment::parse(text)?;
    let value = if a.param == registry::ENABLED {
        params::ParamKind::Bool.parse(&a.value)?
    } else {
        let registry = world.resource::<Registry>();
        let (_, spec) = registry.param(&a.group, &a.param)?;
        spec.kind.parse(&a.value)?
    };
    apply_param(
        world,
        &params::ParamSet {
            group: a.group,
            param: a.param,
            value,
        },
    )
}

/// Applies a checked parameter assignment to the world.
pub fn apply_param(world: &mut World, set: &params::ParamSet) -> Result<(), String> {
    if set.param == registry::ENABLED {
        let params::ParamValue::Bool(on) = set.value else {
            return Err(format!(
                "{}.{}: expects true or false",
                set.group, set.param
            ));
        };
        return match world.resource_mut::<Registry>().set_enabled(&set.group, on) {
            true => Ok(()),
            false => Err(format!("'{}' cannot be switched off", set.group)),
        };
    }
    let access = {
        let registry = world.resource::<Registry>();
        let (access, _) = registry.param(&set.group, &set.param)?;
        access.clone()
    };
    access.set(world, &set.param, &set.value)
}
