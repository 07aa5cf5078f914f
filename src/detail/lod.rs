//! Discrete levels of detail with dither fading (section 10.1): which level an object shows at
//! a distance, and across a band around each switch distance, two levels at once, each keeping
//! the pixels of a screen-space mask the other drops (screen-door transparency, no sorting, and
//! it works in deferred rendering as blending does not).

use crate::sandbox::lighting::dither;

/// What an object draws at some distance: `level` alone (`fade` 0), or while crossing to
/// `level + 1`, both: the coarser one keeps the pixels whose dither threshold is below `fade`
/// and the finer one the others.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Choice {
    pub level: usize,
    /// 0..1 across the band; 0 outside it.
    pub fade: f32,
}

/// The level at `distance` for switch distances `switches` (increasing: level i up to
/// switches[i]), cross-fading over `band` (world units) centred on each switch.
pub fn choose(distance: f32, switches: &[f32], band: f32) -> Choice {
    let half = band.max(0.0) / 2.0;
    for (i, &s) in switches.iter().enumerate() {
        if distance < s - half {
            return Choice {
                level: i,
                fade: 0.0,
            };
        }
        if distance < s + half {
            let fade = if half > 0.0 {
                (distance - (s - half)) / (2.0 * half)
            } else {
                0.0
            };
            return Choice {
                level: i,
                fade: fade.clamp(0.0, 1.0),
            };
        }
    }
    Choice {
        level: switches.len(),
        fade: 0.0,
    }
}

/// The coverage each level draws with: (level, coverage, complementary mask). A level fading
/// out keeps the complement of the mask its successor fades in with.
pub fn coverages(choice: Choice, levels: usize) -> Vec<(usize, f32, bool)> {
    if choice.fade > 0.0 && choice.level + 1 < levels {
        vec![
            (choice.level, choice.fade, true),
            (choice.level + 1, choice.fade, false),
        ]
    } else {
        vec![(choice.level.min(levels.saturating_sub(1)), 1.0, false)]
    }
}

/// Does a level with this coverage (and mask) keep pixel (x, y)?
pub fn keeps(coverage: f32, complement: bool, x: u32, y: u32) -> bool {
    if complement {
        dither::dither_keeps_complement(coverage, x, y)
    } else {
        dither::dither_keeps(coverage, x, y)
    }
}

/// The sandbox's default switch distances for three levels (panel: `detail.lod_near`,
/// `detail.lod_far`).
pub fn switches(near: f32, far: f32) -> [f32; 2] {
    let near = near.max(0.1);
    [near, far.max(near + 0.1)]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn levels_follow_the_distance_and_fade_across_each_band() {
        let s = [10.0, 30.0];
        assert_eq!(
            choose(2.0, &s, 4.0),
            Choice {
                level: 0,
                fade: 0.0
            }
        );
        assert_eq!(
            choose(20.0, &s, 4.0),
            Choice {
                level: 1,
                fade: 0.0
            }
        );
        assert_eq!(
            choose(50.0, &s, 4.0),
            Choice {
                level: 2,
                fade: 0.0
            }
        );
        let mid = choose(10.0, &s, 4.0);
        assert_eq!(mid.level, 0);
        assert!((mid.fade - 0.5).abs() < 1e-6);
        // Monotone through the band, no jump at its ends.
        let mut last = -1.0;
        for i in 0..=40 {
            let c = choose(8.0 + i as f32 * 0.1, &s, 4.0);
            let x = c.level as f32 + c.fade;
            assert!(x >= last - 1e-6);
            last = x;
        }
        assert_eq!(choose(10.0, &s, 0.0).fade, 0.0, "no band: a hard switch");
    }

    #[test]
    fn the_two_masks_of_a_fade_cover_every_pixel_once() {
        for i in 0..=64 {
            let fade = i as f32 / 64.0;
            let parts = coverages(Choice { level: 0, fade }, 3);
            for y in 0..8 {
                for x in 0..8 {
                    let n = parts.iter().filter(|(_, c, m)| keeps(*c, *m, x, y)).count();
                    assert_eq!(n, 1, "fade {fade} pixel ({x}, {y})");
                }
            }
        }
        // The last level has nothing to fade to: it draws alone.
        assert_eq!(
            coverages(
                Choice {
                    level: 2,
                    fade: 0.5
                },
                3
            ),
            vec![(2, 1.0, false)]
        );
    }
}
