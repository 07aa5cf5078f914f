//! Placement, a service of the core: a scene that composes several chapters (the `world`) names
//! the [`Site`]s where each part stands, and builds each chapter's registered part at its site.
//! Chapters ask for a site by name and never for another chapter's coordinates:
//! - the terrain presses its ground to each site's level ([`Sites::shape_ground`]);
//! - the forest keeps out of them ([`Sites::is_clear`]);
//! - anything marked [`OnGround`] is kept standing on whatever solid surface the height fields
//!   publish under it (a walker on the terrain, a table on a clearing).
//!
//! Plain data and plain maths, no renderer: the world scene runs under `MinimalPlugins` too.

use super::heightfield::HeightFields;
use bevy::prelude::*;

/// One named place of a composed scene.
#[derive(Clone, Debug, PartialEq)]
pub struct Site {
    pub name: &'static str,
    /// The centre; `y` is the level the part stands at (a pool's water, a clearing's floor).
    pub centre: Vec3,
    /// The level the ground is pressed to (`centre.y` unless set: a pool's deck stands a little
    /// above its water).
    pub ground: f32,
    /// Half extents in x and z of the flat ground.
    pub half: Vec2,
    /// Width of the band over which the ground blends from the site's level back to its own.
    pub blend: f32,
    /// A pit inside the site: its half extents and depth below the level, where the ground is
    /// pressed down (a pool's basin, so the terrain never shows through its water).
    pub pit: Option<(Vec2, f32)>,
    /// The ground is pressed to the site's level ([`Sites::shape_ground`]).
    pub shapes_ground: bool,
    /// What fills the ground around (a forest) keeps out of it ([`Sites::is_clear`]).
    pub keeps_out: bool,
}

impl Site {
    /// A flat site of `half` extents at `centre`, blending back over `blend`; the ground is
    /// pressed flat there and a forest keeps out.
    pub fn flat(name: &'static str, centre: Vec3, half: Vec2, blend: f32) -> Self {
        Self {
            name,
            centre,
            ground: centre.y,
            half,
            blend,
            pit: None,
            shapes_ground: true,
            keeps_out: true,
        }
    }

    /// A place on the ground as it is (a path, a grove): a forest keeps out, the ground stays.
    pub fn spot(name: &'static str, centre: Vec3, half: Vec2) -> Self {
        Self {
            shapes_ground: false,
            ..Self::flat(name, centre, half, 0.0)
        }
    }

    /// A region a part fills (a terrain, a forest): neither shapes the ground nor keeps out.
    pub fn area(name: &'static str, centre: Vec3, half: Vec2) -> Self {
        Self {
            keeps_out: false,
            ..Self::spot(name, centre, half)
        }
    }

    /// With a pit of `half` extents, `depth` below the centre's level.
    pub fn with_pit(mut self, half: Vec2, depth: f32) -> Self {
        self.pit = Some((half, depth));
        self
    }

    /// With the ground pressed to `level` instead of the centre's.
    pub fn with_ground(mut self, level: f32) -> Self {
        self.ground = level;
        self
    }

    /// Distance in (x, z) from the site's flat rectangle (0 inside it).
    pub fn distance(&self, x: f32, z: f32) -> f32 {
        let q = (Vec2::new(x - self.centre.x, z - self.centre.z).abs() - self.half).max(Vec2::ZERO);
        q.length()
    }

    /// The ground at (x, z) once this site has shaped height `h`.
    pub fn shape(&self, x: f32, z: f32, h: f32) -> f32 {
        let d = self.distance(x, z);
        let w = if self.blend > 0.0 {
            1.0 - smoothstep(d / self.blend)
        } else if d <= 0.0 {
            1.0
        } else {
            0.0
        };
        let mut g = h + (self.ground - h) * w;
        if let Some((half, depth)) = self.pit {
            let q = Vec2::new(x - self.centre.x, z - self.centre.z).abs();
            if q.x <= half.x && q.y <= half.y {
                g = g.min(self.centre.y - depth);
            }
        }
        g
    }
}

fn smoothstep(t: f32) -> f32 {
    let t = t.clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// The sites of the scene now loaded (empty outside composed scenes; reset on every load).
#[derive(Resource, Default, Clone, Debug, PartialEq)]
pub struct Sites(pub Vec<Site>);

impl Sites {
    pub fn get(&self, name: &str) -> Option<&Site> {
        self.0.iter().find(|s| s.name == name)
    }

    /// Adds or replaces a site.
    pub fn set(&mut self, site: Site) {
        match self.0.iter_mut().find(|s| s.name == site.name) {
            Some(s) => *s = site,
            None => self.0.push(site),
        }
    }

    /// The ground at (x, z) once every site has shaped height `h` (in order).
    pub fn shape_ground(&self, x: f32, z: f32, h: f32) -> f32 {
        self.0
            .iter()
            .filter(|s| s.shapes_ground)
            .fold(h, |h, s| s.shape(x, z, h))
    }

    /// Is (x, z) at least `margin` outside the rectangle and blend band of every site that
    /// keeps out?
    pub fn is_clear(&self, x: f32, z: f32, margin: f32) -> bool {
        self.0
            .iter()
            .filter(|s| s.keeps_out)
            .all(|s| s.distance(x, z) >= s.blend + margin)
    }
}

/// Keeps an entity standing on the highest solid surface the height fields publish under it,
/// `offset` above it (where none is published it stays where it is).
#[derive(Component, Clone, Copy, Debug, Default)]
pub struct OnGround {
    pub offset: f32,
}

/// Puts every [`OnGround`] entity on the ground under it (the core runs this each frame, after
/// the chapters have moved things).
pub(crate) fn stand_on_ground(
    fields: Res<HeightFields>,
    mut things: Query<(&OnGround, &mut Transform)>,
) {
    for (g, mut t) in &mut things {
        let p = t.translation;
        if let Some(h) = fields.floor_below(p.x, p.z, f32::INFINITY) {
            let y = h + g.offset;
            if (t.translation.y - y).abs() > 1e-4 {
                t.translation.y = y;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_site_flattens_its_rectangle_and_blends_back_over_its_band() {
        let s = Site::flat("table", Vec3::new(10.0, 2.0, 0.0), Vec2::new(3.0, 2.0), 4.0);
        // Inside: the site's level, whatever the ground was.
        assert_eq!(s.shape(11.0, 1.0, 9.0), 2.0);
        assert_eq!(s.shape(7.0, -2.0, -5.0), 2.0);
        // Half way through the band: half way between.
        let h = s.shape(15.0, 0.0, 6.0);
        assert!((h - 4.0).abs() < 1e-5, "{h}");
        // Beyond the band: untouched.
        assert_eq!(s.shape(17.5, 0.0, 6.0), 6.0);
        // Monotonic across the band.
        let mut last = 2.0;
        for k in 0..=40 {
            let h = s.shape(13.0 + k as f32 * 0.1, 0.0, 6.0);
            assert!(h >= last - 1e-6, "{k}: {h} < {last}");
            last = h;
        }
    }

    #[test]
    fn a_pit_is_pressed_below_the_level_and_the_sites_apply_in_order() {
        let pool =
            Site::flat("pool", Vec3::ZERO, Vec2::splat(10.0), 5.0).with_pit(Vec2::splat(8.0), 2.0);
        assert_eq!(pool.shape(1.0, 1.0, 5.0), -2.0);
        assert_eq!(pool.shape(9.0, 0.0, 5.0), 0.0);
        let deck = pool.clone().with_ground(0.25);
        assert_eq!(deck.shape(9.0, 0.0, 5.0), 0.25);
        assert_eq!(deck.shape(1.0, 1.0, 5.0), -2.0);
        let sites = Sites(vec![
            pool,
            Site::flat("table", Vec3::new(30.0, 1.0, 0.0), Vec2::ONE, 2.0),
            // Neither shapes the ground nor, for the area, keeps anything out.
            Site::spot("school", Vec3::new(0.0, -0.8, 0.0), Vec2::splat(7.0)),
            Site::area("forest", Vec3::ZERO, Vec2::splat(100.0)),
        ]);
        assert!(!sites.is_clear(0.0, 0.0, 0.0) && sites.is_clear(60.0, 60.0, 1.0));
        assert_eq!(sites.shape_ground(0.0, 0.0, 3.0), -2.0);
        assert_eq!(sites.shape_ground(30.5, 0.0, 3.0), 1.0);
        assert_eq!(sites.shape_ground(60.0, 0.0, 3.0), 3.0);
        assert!(!sites.is_clear(14.0, 0.0, 0.0) && sites.is_clear(15.5, 0.0, 0.5));
        assert!(!sites.is_clear(33.5, 0.0, 1.0) && sites.is_clear(34.5, 0.0, 1.0));
        assert_eq!(sites.get("table").map(|s| s.centre.y), Some(1.0));
        assert!(sites.get("caves").is_none());
    }

    #[test]
    fn things_on_the_ground_follow_the_highest_solid_surface() {
        let mut app = App::new();
        let mut fields = HeightFields::default();
        fields.publish(
            "terrain",
            crate::sandbox::HeightField::new(2, Vec2::ZERO, 100.0, vec![3.0; 4]),
        );
        let mut water = crate::sandbox::HeightField::new(2, Vec2::ZERO, 10.0, vec![0.0; 4]);
        water.level = 5.0;
        fields.publish_as("water", water, true);
        app.insert_resource(fields)
            .add_systems(Update, stand_on_ground);
        let a = app
            .world_mut()
            .spawn((
                OnGround { offset: 0.5 },
                Transform::from_xyz(20.0, 40.0, 0.0),
            ))
            .id();
        let b = app
            .world_mut()
            .spawn((OnGround::default(), Transform::from_xyz(0.0, 0.0, 0.0)))
            .id();
        let c = app
            .world_mut()
            .spawn((OnGround::default(), Transform::from_xyz(80.0, 7.0, 0.0)))
            .id();
        app.update();
        let y = |e| app.world().get::<Transform>(e).unwrap().translation.y;
        assert_eq!(y(a), 3.5);
        // Under the water: the solid ground, not the water's surface.
        assert_eq!(y(b), 3.0);
        // Nothing published there: left where it was.
        assert_eq!(y(c), 7.0);
    }
}
