//! What every chapter registers with the core: itself, its parameters, scenes, spawnables,
//! panel and shortcuts. A chapter calls the [`SandboxAppExt`] methods from its `Plugin::build`;
//! the core never names a chapter.

use super::params::{self, ParamSpec, ParamValue};
use super::scene::SceneCtx;
use bevy::prelude::*;
use bevy::reflect::Typed;
use bevy::reflect::structs::Struct;

/// Draws a chapter's own extra panel content, below its generated parameter widgets.
pub type PanelFn = fn(&mut bevy_egui::egui::Ui, &mut World);
/// Checks a chapter's parameters together (a limit no single range expresses).
pub type ParamsCheck = fn(&World) -> Result<(), String>;
/// Builds a scene into the world; everything spawned through the context belongs to the scene.
pub type SceneFn = fn(&mut SceneCtx);
/// Spawns one thing at a point in the world and returns its root entity.
pub type SpawnFn = fn(&mut SceneCtx, Vec3) -> Entity;

/// A parameter struct registered for a group: `Resource + Reflect` with a `Default`.
pub trait ChapterParams: Resource<Mutability = bevy::ecs::component::Mutable> + Struct + Typed + Default {}
impl<T: Resource<Mutability = bevy::ecs::component::Mutable> + Struct + Typed + Default> ChapterParams for T {}

/// Type-erased access to one group's parameter resource.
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

/// One entry of the chapter list: a chapter plugin, or the core's own settings.
pub struct Group {
    pub id: &'static str,
    pub title: &'static str,
    /// One line: what the chapter shows, with the book's chapter number.
    pub about: &'static str,
    /// The core's own group cannot be switched off.
    pub toggleable: bool,
    pub enabled: bool,
    pub params: Option<ParamsAccess>,
    pub panel: Option<PanelFn>,
    /// Run on `--set` values before anything starts; an error exits with status 2.
    pub check: Option<ParamsCheck>,
}

pub struct SceneDef {
    pub name: &'static str,
    /// The group that registered it; loading the scene switches that group on.
    pub group: &'static str,
    pub about: &'static str,
    pub build: SceneFn,
}

pub struct SpawnableDef {
    pub id: &'static str,
    pub label: &'static str,
    pub group: &'static str,
    pub spawn: SpawnFn,
}

/// A command-line subcommand a chapter adds (`sandbox lsystem ...`): it gets the arguments after
/// its name and returns the exit status.
pub struct SubcommandDef {
    pub name: &'static str,
    pub about: &'static str,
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
    pub spawnables: Vec<SpawnableDef>,
    pub shortcuts: Vec<Shortcut>,
    pub subcommands: Vec<SubcommandDef>,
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

    pub fn spawnable(&self, id: &str) -> Option<&SpawnableDef> {
        self.spawnables.iter().find(|s| s.id == id)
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

    /// Parameter access for `group.param`, or a message naming the valid choices.
    pub fn param(&self, group: &str, param: &str) -> Result<(&ParamsAccess, &ParamSpec), String> {
        let g = self.group(group).ok_or_else(|| {
            format!(
                "unknown plugin '{group}'; known plugins: {}",
                self.group_ids().join(", ")
            )
        })?;
        let access = g
            .params
            .as_ref()
            .ok_or_else(|| format!("plugin '{group}' has no parameters"))?;
        let spec = access.spec(param).ok_or_else(|| {
            let names: Vec<_> = access.specs.iter().map(|s| s.name).collect();
            format!(
                "unknown parameter '{group}.{param}'; parameters of {group}: {}",
                names.join(", ")
            )
        })?;
        Ok((access, spec))
    }
}

/// A run condition: true while the chapter is switched on.
pub fn chapter_enabled(id: &'static str) -> impl FnMut(Option<Res<Registry>>) -> bool + Clone {
    move |registry: Option<Res<Registry>>| registry.is_some_and(|r| r.is_enabled(id))
}

/// How chapter plugins register with the core.
pub trait SandboxAppExt {
    /// Registers a chapter that can be switched on and off at run time.
    fn add_chapter(&mut self, id: &'static str, title: &'static str, about: &'static str)
    -> &mut Self;
    /// Registers the core's own (always on) settings group.
    fn add_core_group(&mut self, id: &'static str, title: &'static str, about: &'static str)
    -> &mut Self;
    /// Inserts `P::default()` as a resource and exposes its fields as the group's parameters.
    fn add_params<P: ChapterParams>(&mut self, group: &'static str) -> &mut Self;
    fn add_panel(&mut self, group: &'static str, panel: PanelFn) -> &mut Self;
    fn add_params_check(&mut self, group: &'static str, check: ParamsCheck) -> &mut Self;
    fn add_scene(&mut self, scene: SceneDef) -> &mut Self;
    fn add_spawnable(&mut self, spawnable: SpawnableDef) -> &mut Self;
    fn add_shortcut(&mut self, group: &'static str, keys: &'static str, action: &'static str)
    -> &mut Self;
    fn add_subcommand(&mut self, name: &'static str, about: &'static str, run: fn(&[String]) -> i32)
    -> &mut Self;
}

fn registry(app: &mut App) -> Mut<'_, Registry> {
    app.world_mut().get_resource_or_init::<Registry>()
}

fn push_group(app: &mut App, id: &'static str, title: &'static str, about: &'static str, toggleable: bool) {
    let mut r = registry(app);
    if r.group(id).is_some() {
        warn!("group '{id}' registered twice; keeping the first");
        return;
    }
    r.groups.push(Group {
        id,
        title,
        about,
        toggleable,
        enabled: true,
        params: None,
        panel: None,
        check: None,
    });
}

impl SandboxAppExt for App {
    fn add_chapter(&mut self, id: &'static str, title: &'static str, about: &'static str) -> &mut Self {
        push_group(self, id, title, about, true);
        self
    }

    fn add_core_group(&mut self, id: &'static str, title: &'static str, about: &'static str) -> &mut Self {
        push_group(self, id, title, about, false);
        self
    }

    fn add_params<P: ChapterParams>(&mut self, group: &'static str) -> &mut Self {
        self.init_resource::<P>();
        let access = ParamsAccess::of::<P>();
        match registry(self).group_mut(group) {
            Some(g) => g.params = Some(access),
            None => warn!("add_params: no group '{group}'; call add_chapter first"),
        }
        self
    }

    fn add_params_check(&mut self, group: &'static str, check: ParamsCheck) -> &mut Self {
        if let Some(g) = registry(self).group_mut(group) {
            g.check = Some(check);
        }
        self
    }

    fn add_panel(&mut self, group: &'static str, panel: PanelFn) -> &mut Self {
        if let Some(g) = registry(self).group_mut(group) {
            g.panel = Some(panel);
        }
        self
    }

    fn add_scene(&mut self, scene: SceneDef) -> &mut Self {
        registry(self).scenes.push(scene);
        self
    }

    fn add_spawnable(&mut self, spawnable: SpawnableDef) -> &mut Self {
        registry(self).spawnables.push(spawnable);
        self
    }

    fn add_shortcut(&mut self, group: &'static str, keys: &'static str, action: &'static str) -> &mut Self {
        registry(self).shortcuts.push(Shortcut { keys, action, group });
        self
    }

    fn add_subcommand(&mut self, name: &'static str, about: &'static str, run: fn(&[String]) -> i32) -> &mut Self {
        registry(self).subcommands.push(SubcommandDef { name, about, run });
        self
    }
}
