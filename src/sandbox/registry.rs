//! What every chapter registers with the core: itself, its parameter sections, scenes, named
//! views, spawnables, panel, shortcuts, subcommands, benchmark cases and model handlers.
//!
//! A chapter calls [`SandboxAppExt::add_chapter`] once from its `Plugin::build` and registers
//! everything through the returned [`ChapterBuilder`], which is scoped to that chapter, so no
//! group id is repeated and nothing can be registered into an unknown group. Registering a
//! chapter, scene, spawnable, view, benchmark case or parameter name twice stops the app at
//! start-up with a message naming both owners (a programming error, found by any test that
//! builds the app). The core never names a chapter.

use super::bookmarks::Bookmark;
use super::camera::{CameraMode, View};
use super::params::{self, ParamSpec, ParamValue};
use super::scene::SceneCtx;
use bevy::ecs::schedule::{IntoScheduleConfigs, ScheduleLabel};
use bevy::ecs::system::ScheduleSystem;
use bevy::prelude::*;
use bevy::reflect::Typed;
use bevy::reflect::structs::Struct;
use std::path::Path;

/// Draws a chapter's own extra panel content, above its generated parameter widgets.
pub type PanelFn = fn(&mut bevy_egui::egui::Ui, &mut World);
/// Checks a chapter's parameters together (a limit no single range expresses).
pub type ParamsCheck = fn(&World) -> Result<(), String>;
/// Builds a scene into the world; everything spawned through the context belongs to the scene.
pub type SceneFn = fn(&mut SceneCtx);
/// Spawns one thing at a point in the world and returns its root entity.
pub type SpawnFn = fn(&mut SceneCtx, Vec3) -> Entity;
/// Builds a chapter's part of a composed scene at its named site (see [`super::placement`]).
pub type PartFn = fn(&mut SceneCtx, &super::placement::Site);

/// The name every chapter answers to for its switch: `--set water.enabled=false`.
pub const ENABLED: &str = "enabled";

/// A parameter struct registered for a group: `Resource + Reflect` with a `Default`.
pub trait ChapterParams:
    Resource<Mutability = bevy::ecs::component::Mutable> + Struct + Typed + Default
{
}
impl<T: Resource<Mutability = bevy::ecs::component::Mutable> + Struct + Typed + Default>
    ChapterParams for T
{
}

/// Type-erased access to one parameter resource (one section of a group).
#[derive(Clone)]
pub struct ParamsAccess {
    pub specs: Vec<ParamSpec>,
    read: for<'a> fn(&'a World) -> Option<&'a dyn Struct>,
    write: fn(&mut World, &mut dyn FnMut(&mut dyn Struct)),
}

fn read_res<P: ChapterParams>(world: &World) -> Option<&dyn Struct> {
    world.get_resource::<P>().map(|p| p as &dyn Struct)
}

fn write_res<P: ChapterParams>(world: &mut World, f: &mut dyn FnMut(&mut dyn Struct)) {
    if let Some(mut p) = world.get_resource_mut::<P>() {
        f(p.as_mut());
    }
}

impl ParamsAccess {
    pub fn of<P: ChapterParams>() -> Self {
        Self {
            specs: params::specs_of::<P>(),
            read: read_res::<P>,
            write: write_res::<P>,
        }
    }

    pub fn spec(&self, name: &str) -> Option<&ParamSpec> {
        self.specs.iter().find(|s| s.name == name)
    }

    pub fn get(&self, world: &World, name: &str) -> Option<ParamValue> {
        (self.read)(world).and_then(|p| params::get_param(p, name))
    }

    /// Checks the value against the spec, then writes it. Change detection fires only on a
    /// successful write.
    pub fn set(&self, world: &mut World, name: &str, value: &ParamValue) -> Result<(), String> {
        let spec = self
            .spec(name)
            .ok_or_else(|| format!("no parameter named '{name}'"))?;
        spec.kind.check(value)?;
        let mut result = Err("the parameter resource is missing".to_string());
        (self.write)(world, &mut |p| result = params::set_param(p, name, value));
        result
    }
}

/// One parameter struct of a chapter, shown as a sub-section of its panel. Parameter names are
/// unique across a chapter's sections, so they are still written `chapter.param`.
#[derive(Clone)]
pub struct ParamSection {
    /// Empty for the chapter's main section.
    pub title: &'static str,
    pub access: ParamsAccess,
}

/// One entry of the chapter list: a chapter plugin, or the core's own settings.
pub struct Group {
    pub id: &'static str,
    pub title: &'static str,
    /// One line: what the chapter shows, with the book's chapter number.
    pub about: &'static str,
    /// The core's own group cannot be switched off.
    pub toggleable: bool,
    pub enabled: bool,
    pub sections: Vec<ParamSection>,
    pub panel: Option<PanelFn>,
    /// Run on `--set` values before anything starts; an error exits with status 2.
    pub check: Option<ParamsCheck>,
}

impl Group {
    /// The section holding `name`, and its spec.
    pub fn param(&self, name: &str) -> Option<(&ParamsAccess, &ParamSpec)> {
        self.sections
            .iter()
            .find_map(|s| s.access.spec(name).map(|spec| (&s.access, spec)))
    }

    /// Every parameter name of the group, in panel order.
    pub fn param_names(&self) -> Vec<&'static str> {
        self.sections
            .iter()
            .flat_map(|s| s.access.specs.iter().map(|p| p.name))
            .collect()
    }
}

pub struct SceneDef {
    pub name: &'static str,
    /// The group that registered it; loading the scene switches that group on.
    pub group: &'static str,
    pub about: &'static str,
    pub build: SceneFn,
}

/// A chapter's part of a composed scene (the `world`): built at the site of the same name.
pub struct PartDef {
    pub name: &'static str,
    pub group: &'static str,
    pub about: &'static str,
    pub build: PartFn,
}

pub struct SpawnableDef {
    pub id: &'static str,
    pub label: &'static str,
    pub group: &'static str,
    pub spawn: SpawnFn,
}

/// A named camera view of a scene, shipped by the chapter (the user's own views are bookmarks):
/// `--view NAME` and the panel's view list select it.
#[derive(Clone, Debug)]
pub struct ViewDef {
    pub name: &'static str,
    pub scene: &'static str,
    pub group: &'static str,
    pub about: &'static str,
    pub view: View,
}

impl ViewDef {
    pub fn bookmark(&self) -> Bookmark {
        Bookmark {
            view: self.view,
            mode: CameraMode::Orbit,
        }
    }
}

/// A rendering `sandbox bench` times: a scene with parameter values, from one camera.
#[derive(Clone, Debug)]
pub struct BenchCase {
    /// `chapter.case`, filled in by the builder from the chapter id and the case's name.
    pub name: String,
    pub group: &'static str,
    pub about: &'static str,
    pub scene: &'static str,
    /// `plugin.param=value` assignments, checked like `--set` when the bench runs.
    pub sets: Vec<String>,
    /// A view of the scene registered with [`ChapterBuilder::view`], or none for the scene's own.
    pub view: Option<&'static str>,
    pub frames: u32,
    pub size: UVec2,
    /// The case's picture is part of its result: `sandbox bench` writes it as a PNG (into
    /// `--images DIR`, `bench-images` by default) even without `--images`.
    pub image: bool,
}

impl BenchCase {
    /// A case of `frames` frames at `size` of `scene` with `sets` applied.
    pub fn new(name: &str, about: &'static str, scene: &'static str, sets: &[&str]) -> Self {
        Self {
            name: name.to_string(),
            group: "",
            about,
            scene,
            sets: sets.iter().map(|s| s.to_string()).collect(),
            view: None,
            frames: 12,
            size: UVec2::new(640, 360),
            image: false,
        }
    }

    /// The picture belongs to the result (see [`BenchCase::image`]).
    pub fn with_image(mut self) -> Self {
        self.image = true;
        self
    }

    pub fn frames(mut self, frames: u32) -> Self {
        self.frames = frames;
        self
    }

    pub fn size(mut self, w: u32, h: u32) -> Self {
        self.size = UVec2::new(w, h);
        self
    }

    pub fn view(mut self, view: &'static str) -> Self {
        self.view = Some(view);
        self
    }
}

/// How much a chapter wants to open a model file: the enabled chapter with the highest claim
/// opens it.
pub type ModelClaim = fn(&Path) -> Option<i32>;
/// Opens a model file the chapter claimed.
pub type ModelOpen = fn(&mut World, &Path);

/// A chapter's handler for [`super::OpenModel`] (`--model`, drag and drop).
#[derive(Clone, Copy)]
pub struct ModelHandler {
    pub group: &'static str,
    /// `Some(priority)` when the chapter can show the file.
    pub claim: ModelClaim,
    pub open: ModelOpen,
}

/// An edit a user makes with one of a chapter's tools (a voxel brush stroke), made from a
/// seed so that a script (`sandbox soak`) can make it without knowing the chapter: it returns
/// whether it did anything (nothing while, say, no voxel world is loaded).
pub type ScriptedEditFn = fn(&mut World, u64) -> bool;

#[derive(Clone, Copy)]
pub struct ScriptedEdit {
    pub group: &'static str,
    pub name: &'static str,
    pub run: ScriptedEditFn,
}

/// A command-line subcommand a chapter adds (`sandbox lsystem ...`): it gets the arguments after
/// its name and returns the exit status.
pub struct SubcommandDef {
    pub name: &'static str,
    pub about: &'static str,
    pub group: &'static str,
    pub run: fn(&[String]) -> i32,
}

/// A key binding, listed in the F1 help overlay.
#[derive(Clone, Debug)]
pub struct Shortcut {
    pub keys: &'static str,
    pub action: &'static str,
    pub group: &'static str,
}

/// Everything registered so far, in registration order.
#[derive(Resource, Default)]
pub struct Registry {
    pub groups: Vec<Group>,
    pub scenes: Vec<SceneDef>,
    pub views: Vec<ViewDef>,
    pub spawnables: Vec<SpawnableDef>,
    pub parts: Vec<PartDef>,
    pub shortcuts: Vec<Shortcut>,
    pub subcommands: Vec<SubcommandDef>,
    pub bench_cases: Vec<BenchCase>,
    pub model_handlers: Vec<ModelHandler>,
    /// Edits a user makes with a chapter's tools, for scripts (the soak).
    pub scripted_edits: Vec<ScriptedEdit>,
    /// What each chapter's knobs are at each quality level.
    pub quality_knobs: Vec<super::quality::QualityKnob>,
}

impl Registry {
    pub fn group(&self, id: &str) -> Option<&Group> {
        self.groups.iter().find(|g| g.id == id)
    }

    pub fn group_mut(&mut self, id: &str) -> Option<&mut Group> {
        self.groups.iter_mut().find(|g| g.id == id)
    }

    pub fn scene(&self, name: &str) -> Option<&SceneDef> {
        self.scenes.iter().find(|s| s.name == name)
    }

    pub fn part(&self, name: &str) -> Option<&PartDef> {
        self.parts.iter().find(|p| p.name == name)
    }

    pub fn spawnable(&self, id: &str) -> Option<&SpawnableDef> {
        self.spawnables.iter().find(|s| s.id == id)
    }

    pub fn view(&self, name: &str) -> Option<&ViewDef> {
        self.views.iter().find(|v| v.name == name)
    }

    /// The views registered for `scene`.
    pub fn views_of<'a>(&'a self, scene: &'a str) -> impl Iterator<Item = &'a ViewDef> + 'a {
        self.views.iter().filter(move |v| v.scene == scene)
    }

    pub fn is_enabled(&self, id: &str) -> bool {
        self.group(id).is_some_and(|g| g.enabled)
    }

    /// Switches a chapter on or off. Returns false for an unknown id or the core group.
    pub fn set_enabled(&mut self, id: &str, enabled: bool) -> bool {
        match self.group_mut(id) {
            Some(g) if g.toggleable => {
                g.enabled = enabled;
                true
            }
            _ => false,
        }
    }

    pub fn group_ids(&self) -> Vec<&'static str> {
        self.groups.iter().map(|g| g.id).collect()
    }

    pub fn scene_names(&self) -> Vec<&'static str> {
        self.scenes.iter().map(|s| s.name).collect()
    }

    /// The group that owns `name` of a kind, for the duplicate check's message.
    fn owner(&self, kind: &str, name: &str) -> Option<&'static str> {
        match kind {
            "scene" => self.scene(name).map(|s| s.group),
            "spawnable" => self.spawnable(name).map(|s| s.group),
            "part" => self.part(name).map(|p| p.group),
            "view" => self.view(name).map(|v| v.group),
            "bench case" => self
                .bench_cases
                .iter()
                .find(|c| c.name == name)
                .map(|c| c.group),
            "subcommand" => self
                .subcommands
                .iter()
                .find(|c| c.name == name)
                .map(|c| c.group),
            _ => None,
        }
    }

    /// Parameter access for `group.param`, or a message naming the valid choices.
    pub fn param(&self, group: &str, param: &str) -> Result<(&ParamsAccess, &ParamSpec), String> {
        let g = self.group(group).ok_or_else(|| {
            format!(
                "unknown plugin '{group}'; known plugins: {}",
                self.group_ids().join(", ")
            )
        })?;
        if g.sections.is_empty() {
            return Err(format!("plugin '{group}' has no parameters"));
        }
        g.param(param).ok_or_else(|| {
            let mut names = g.param_names();
            if g.toggleable {
                names.push(ENABLED);
            }
            format!(
                "unknown parameter '{group}.{param}'; parameters of {group}: {}",
                names.join(", ")
            )
        })
    }
}

/// A run condition: true while the chapter is switched on.
pub fn chapter_enabled(id: &'static str) -> impl FnMut(Option<Res<Registry>>) -> bool + Clone {
    move |registry: Option<Res<Registry>>| registry.is_some_and(|r| r.is_enabled(id))
}

/// The systems of one chapter, in `Update`, `PostUpdate` and `FixedUpdate`: gated once, by the
/// chapter's switch. [`ChapterBuilder::systems`] puts systems here.
#[derive(SystemSet, Debug, Clone, PartialEq, Eq, Hash)]
pub struct ChapterSystems(pub &'static str);

/// How chapter plugins register with the core.
pub trait SandboxAppExt {
    /// Registers a chapter that can be switched on and off at run time, and returns the
    /// builder for everything it adds.
    fn add_chapter(
        &mut self,
        id: &'static str,
        title: &'static str,
        about: &'static str,
    ) -> ChapterBuilder<'_>;
    /// Registers the core's own (always on) settings group.
    fn add_core_group(
        &mut self,
        id: &'static str,
        title: &'static str,
        about: &'static str,
    ) -> ChapterBuilder<'_>;
}

fn registry(app: &mut App) -> Mut<'_, Registry> {
    app.world_mut().get_resource_or_init::<Registry>()
}

/// Stops the app at start-up: a chapter registered something twice or out of order.
#[track_caller]
fn registration_error(msg: String) -> ! {
    panic!("sandbox registration error: {msg}")
}

fn push_group<'a>(
    app: &'a mut App,
    id: &'static str,
    title: &'static str,
    about: &'static str,
    toggleable: bool,
) -> ChapterBuilder<'a> {
    let mut r = registry(app);
    if r.group(id).is_some() {
        registration_error(format!(
            "chapter '{id}' is registered twice (its plugin was added twice, or two chapters use one id)"
        ));
    }
    if id.is_empty() || id.contains(['.', ' ', '=']) {
        registration_error(format!(
            "chapter id '{id}' must be a non-empty word without '.', ' ' or '='"
        ));
    }
    r.groups.push(Group {
        id,
        title,
        about,
        toggleable,
        enabled: true,
        sections: Vec::new(),
        panel: None,
        check: None,
    });
    if toggleable {
        let enabled = chapter_enabled(id);
        app.configure_sets(Update, ChapterSystems(id).run_if(enabled.clone()))
            .configure_sets(PostUpdate, ChapterSystems(id).run_if(enabled.clone()))
            .configure_sets(FixedUpdate, ChapterSystems(id).run_if(enabled));
    }
    ChapterBuilder { app, id }
}

impl SandboxAppExt for App {
    fn add_chapter(
        &mut self,
        id: &'static str,
        title: &'static str,
        about: &'static str,
    ) -> ChapterBuilder<'_> {
        push_group(self, id, title, about, true)
    }

    fn add_core_group(
        &mut self,
        id: &'static str,
        title: &'static str,
        about: &'static str,
    ) -> ChapterBuilder<'_> {
        push_group(self, id, title, about, false)
    }
}

/// Registers one chapter's parts; returned by [`SandboxAppExt::add_chapter`].
pub struct ChapterBuilder<'a> {
    app: &'a mut App,
    id: &'static str,
}

impl<'a> ChapterBuilder<'a> {
    /// The chapter's id.
    pub fn id(&self) -> &'static str {
        self.id
    }

    /// The app, for what is not a registration (resources, plugins, messages).
    pub fn app(&mut self) -> &mut App {
        self.app
    }

    /// Inserts `P::default()` and exposes its fields as the chapter's main parameters.
    pub fn params<P: ChapterParams>(self) -> Self {
        self.params_section::<P>("")
    }

    /// Another parameter struct, shown as the sub-section `title` of the chapter's panel. Its
    /// field names must differ from the chapter's other parameters and from `enabled`.
    pub fn params_section<P: ChapterParams>(self, title: &'static str) -> Self {
        if self.app.world().contains_resource::<P>() {
            registration_error(format!(
                "chapter '{}': parameter struct {} is registered twice",
                self.id,
                P::type_path()
            ));
        }
        self.app.init_resource::<P>();
        let access = ParamsAccess::of::<P>();
        let id = self.id;
        let mut r = registry(self.app);
        let g = r.group_mut(id).expect("the builder's group exists");
        for spec in &access.specs {
            if spec.name == ENABLED || g.param(spec.name).is_some() {
                registration_error(format!(
                    "chapter '{id}': parameter '{}' is registered twice (section '{title}')",
                    spec.name
                ));
            }
        }
        if g.sections.iter().any(|s| s.title == title) {
            registration_error(format!(
                "chapter '{id}': parameter section '{title}' is registered twice"
            ));
        }
        g.sections.push(ParamSection { title, access });
        self
    }

    /// One of the chapter's parameters by quality level (`sandbox.quality`): its values at low,
    /// medium and high as the command line writes them; high should be its default.
    pub fn quality(self, param: &'static str, values: [&'static str; 3]) -> Self {
        let group = self.id;
        registry(self.app)
            .quality_knobs
            .push(super::quality::QualityKnob {
                group,
                param,
                values,
            });
        self
    }

    /// The chapter's own panel part (what it shows now: clips, counts), above its sliders.
    pub fn panel(self, panel: PanelFn) -> Self {
        let id = self.id;
        registry(self.app).group_mut(id).expect("group").panel = Some(panel);
        self
    }

    /// A check of the chapter's parameters together, run on `--set` values.
    pub fn check(self, check: ParamsCheck) -> Self {
        let id = self.id;
        registry(self.app).group_mut(id).expect("group").check = Some(check);
        self
    }

    fn unique(&mut self, kind: &str, name: &str) {
        if let Some(owner) = registry(self.app).owner(kind, name) {
            registration_error(format!(
                "chapter '{}': {kind} '{name}' is registered twice (first by '{owner}')",
                self.id
            ));
        }
    }

    /// A scene; loading it switches the chapter on.
    pub fn scene(mut self, name: &'static str, about: &'static str, build: SceneFn) -> Self {
        self.unique("scene", name);
        let group = self.id;
        registry(self.app).scenes.push(SceneDef {
            name,
            group,
            about,
            build,
        });
        self
    }

    /// A named view of one of this chapter's scenes (registered before it).
    pub fn view(
        mut self,
        scene: &'static str,
        name: &'static str,
        about: &'static str,
        view: View,
    ) -> Self {
        self.unique("view", name);
        let group = self.id;
        let mut r = registry(self.app);
        match r.scene(scene) {
            Some(s) if s.group == group => {}
            Some(s) => registration_error(format!(
                "chapter '{group}': view '{name}' names scene '{scene}' of chapter '{}'",
                s.group
            )),
            None => registration_error(format!(
                "chapter '{group}': view '{name}' names scene '{scene}', which is not registered (register the scene first)"
            )),
        }
        r.views.push(ViewDef {
            name,
            scene,
            group,
            about,
            view,
        });
        self
    }

    /// Something the palette places.
    pub fn spawnable(mut self, id: &'static str, label: &'static str, spawn: SpawnFn) -> Self {
        self.unique("spawnable", id);
        let group = self.id;
        registry(self.app).spawnables.push(SpawnableDef {
            id,
            label,
            group,
            spawn,
        });
        self
    }

    /// A part of composed scenes, built at the site named `name` (see [`super::placement`]).
    pub fn part(mut self, name: &'static str, about: &'static str, build: PartFn) -> Self {
        self.unique("part", name);
        let group = self.id;
        registry(self.app).parts.push(PartDef {
            name,
            group,
            about,
            build,
        });
        self
    }

    /// A key binding, listed in the F1 help.
    pub fn shortcut(self, keys: &'static str, action: &'static str) -> Self {
        let group = self.id;
        registry(self.app).shortcuts.push(Shortcut {
            keys,
            action,
            group,
        });
        self
    }

    /// `sandbox NAME ...`.
    pub fn subcommand(
        mut self,
        name: &'static str,
        about: &'static str,
        run: fn(&[String]) -> i32,
    ) -> Self {
        self.unique("subcommand", name);
        let group = self.id;
        registry(self.app).subcommands.push(SubcommandDef {
            name,
            about,
            group,
            run,
        });
        self
    }

    /// The chapter starts switched off (the panel's switch or `--set <chapter>.enabled=true`
    /// turns it on): for a chapter that changes every scene, while it is unfinished.
    pub fn starts_off(self) -> Self {
        let id = self.id;
        if let Some(g) = registry(self.app).groups.iter_mut().find(|g| g.id == id) {
            g.enabled = false;
        }
        self
    }

    /// A case of `sandbox bench`, named `chapter.name`; its scene and view must be registered.
    pub fn bench_case(mut self, mut case: BenchCase) -> Self {
        case.name = format!("{}.{}", self.id, case.name);
        case.group = self.id;
        let name = case.name.clone();
        self.unique("bench case", &name);
        let mut r = registry(self.app);
        if r.scene(case.scene).is_none() {
            registration_error(format!(
                "bench case '{name}' names scene '{}', which is not registered",
                case.scene
            ));
        }
        if let Some(v) = case.view
            && r.view(v).is_none_or(|v| v.scene != case.scene)
        {
            registration_error(format!(
                "bench case '{name}' names view '{v}', which is not a view of scene '{}'",
                case.scene
            ));
        }
        r.bench_cases.push(case);
        self
    }

    /// Opens model files the chapter claims (see [`ModelHandler`]).
    pub fn model_handler(self, claim: ModelClaim, open: ModelOpen) -> Self {
        let group = self.id;
        registry(self.app)
            .model_handlers
            .push(ModelHandler { group, claim, open });
        self
    }

    /// An edit a script can make with the chapter's tools (see [`ScriptedEdit`]).
    pub fn scripted_edit(self, name: &'static str, run: ScriptedEditFn) -> Self {
        let group = self.id;
        registry(self.app)
            .scripted_edits
            .push(ScriptedEdit { group, name, run });
        self
    }

    /// Systems that run only while the chapter is on (its [`ChapterSystems`] set).
    pub fn systems<M>(
        self,
        schedule: impl ScheduleLabel,
        systems: impl IntoScheduleConfigs<ScheduleSystem, M>,
    ) -> Self {
        let set = ChapterSystems(self.id);
        self.app.add_systems(schedule, systems.in_set(set));
        self
    }
}
