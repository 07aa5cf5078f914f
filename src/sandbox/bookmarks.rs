#![cfg_attr(
    not(test),
    deny(
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::indexing_slicing,
        clippy::panic
    )
)]
//! Camera bookmarks: named views kept in a JSON file in the working directory.
//!
//! The file is read at start. A file that cannot be read or parsed is reported and left alone:
//! the store is marked read-only so that nothing the user wrote by hand is overwritten. Saves go
//! to a temporary file first and are renamed into place.

use super::camera::{CameraMode, View};
use bevy::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

pub const DEFAULT_FILE: &str = "sandbox-bookmarks.json";

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Bookmark {
    pub view: View,
    pub mode: CameraMode,
}

#[derive(Serialize, Deserialize, Default, Debug, PartialEq)]
struct FileFormat {
    version: u32,
    bookmarks: BTreeMap<String, Bookmark>,
}

const VERSION: u32 = 1;

#[derive(Resource, Debug, Clone, PartialEq)]
pub struct Bookmarks {
    pub path: PathBuf,
    pub entries: BTreeMap<String, Bookmark>,
    /// Why the file could not be loaded; while set, nothing is written to it.
    pub load_error: Option<String>,
}

impl Bookmarks {
    /// An empty store that saves to `path`.
    pub fn new(path: impl Into<PathBuf>) -> Self {
        Self {
            path: path.into(),
            entries: BTreeMap::new(),
            load_error: None,
        }
    }

    /// Loads `path`. A missing file is an empty store; a broken one is an error.
    pub fn load(path: impl Into<PathBuf>) -> Result<Self, String> {
        let path = path.into();
        let text = match std::fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Self::new(path)),
            Err(e) => {
                return Err(format!(
                    "cannot read bookmarks file {}: {e}",
                    path.display()
                ));
            }
        };
        let file: FileFormat = serde_json::from_str(&text).map_err(|e| {
            format!(
                "bookmarks file {} is not valid: {e} (expected {{\"version\": 1, \"bookmarks\": {{name: {{view, mode}}}}}}); \
                 it is left untouched, fix or remove it to save bookmarks",
                path.display()
            )
        })?;
        if file.version != VERSION {
            return Err(format!(
                "bookmarks file {} has version {}, this sandbox reads version {VERSION}; it is left untouched",
                path.display(),
                file.version
            ));
        }
        if let Some((name, _)) = file
            .bookmarks
            .iter()
            .find(|(_, b)| !view_is_finite(&b.view))
        {
            return Err(format!(
                "bookmark '{name}' in {} has a non-finite or non-positive value; it is left untouched",
                path.display()
            ));
        }
        Ok(Self {
            path,
            entries: file.bookmarks,
            load_error: None,
        })
    }

    /// Loads, or on error keeps an empty read-only store that remembers why.
    pub fn load_or_report(path: impl Into<PathBuf>) -> Self {
        let path = path.into();
        match Self::load(path.clone()) {
            Ok(b) => b,
            Err(e) => {
                error!("{e}");
                Self {
                    load_error: Some(e),
                    ..Self::new(path)
                }
            }
        }
    }

    pub fn get(&self, name: &str) -> Result<&Bookmark, String> {
        self.entries.get(name).ok_or_else(|| {
            let names: Vec<&str> = self.entries.keys().map(String::as_str).collect();
            if names.is_empty() {
                format!(
                    "unknown bookmark '{name}': {} has no bookmarks",
                    self.path.display()
                )
            } else {
                format!("unknown bookmark '{name}'; bookmarks: {}", names.join(", "))
            }
        })
    }

    /// Adds or replaces a bookmark and saves the file.
    pub fn put(&mut self, name: &str, bookmark: Bookmark) -> Result<(), String> {
        let name = name.trim();
        if name.is_empty() {
            return Err("a bookmark needs a name".into());
        }
        if let Some(e) = &self.load_error {
            return Err(format!("not saved: {e}"));
        }
        self.entries.insert(name.to_string(), bookmark);
        self.save()
    }

    pub fn remove(&mut self, name: &str) -> Result<(), String> {
        if let Some(e) = &self.load_error {
            return Err(format!("not saved: {e}"));
        }
        self.entries.remove(name);
        self.save()
    }

    fn save(&self) -> Result<(), String> {
        let file = FileFormat {
            version: VERSION,
            bookmarks: self.entries.clone(),
        };
        let text = serde_json::to_string_pretty(&file).map_err(|e| e.to_string())?;
        write_atomic(&self.path, text.as_bytes())
            .map_err(|e| format!("cannot save bookmarks to {}: {e}", self.path.display()))
    }
}

fn view_is_finite(v: &View) -> bool {
    v.focus.is_finite()
        && v.yaw.is_finite()
        && v.pitch.is_finite()
        && v.distance.is_finite()
        && v.distance > 0.0
}

/// Writes a file by writing a sibling temporary file and renaming it over the target.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    // Write and flush the new file to the disk, then rename it over the old one and flush the
    // folder, so a crash leaves either the old file or the new one whole; on any failure the
    // temp file is removed and the old file stays as it was.
    let written = (|| {
        use std::io::Write;
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = written {
        let _ = std::fs::remove_file(&tmp);
        return Err(e);
    }
    // Flushing the folder's entry is best effort (not every platform opens folders).
    if let Ok(d) = std::fs::File::open(dir) {
        let _ = d.sync_all();
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_failed_save_leaves_the_old_file_and_no_temp_file() {
        let d = tmpdir("atomic");
        let path = d.join("world.bin");
        write_atomic(&path, b"old").unwrap();
        // A folder where the file should go: the rename fails after the temp file was written.
        let blocked = d.join("blocked");
        std::fs::create_dir_all(blocked.join("inside")).unwrap();
        assert!(write_atomic(&blocked, b"new").is_err());
        assert_eq!(std::fs::read(&path).unwrap(), b"old");
        let left: Vec<_> = std::fs::read_dir(&d)
            .unwrap()
            .filter_map(|e| e.ok())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n.contains(".tmp-"))
            .collect();
        assert!(left.is_empty(), "temp files left: {left:?}");
        // A good save replaces the old file whole.
        write_atomic(&path, b"newer").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"newer");
    }

    fn tmpdir(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("sandbox-bm-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn round_trip() {
        let d = tmpdir("rt");
        let path = d.join("b.json");
        let mut b = Bookmarks::load(&path).unwrap();
        assert!(b.entries.is_empty());
        let bm = Bookmark {
            view: View {
                focus: Vec3::new(1.0, 2.0, 3.0),
                yaw: 0.1,
                pitch: 0.2,
                distance: 7.0,
            },
            mode: CameraMode::Fly,
        };
        b.put("front", bm).unwrap();
        let again = Bookmarks::load(&path).unwrap();
        assert_eq!(again.get("front").unwrap(), &bm);
        assert!(again.get("back").unwrap_err().contains("front"));
    }

    #[test]
    fn corrupt_file_is_reported_and_not_overwritten() {
        let d = tmpdir("corrupt");
        let path = d.join("b.json");
        std::fs::write(&path, "{ this is not json").unwrap();
        let err = Bookmarks::load(&path).unwrap_err();
        assert!(err.contains("not valid"), "{err}");
        let mut b = Bookmarks::load_or_report(&path);
        let bm = Bookmark {
            view: View::default(),
            mode: CameraMode::Orbit,
        };
        assert!(b.put("x", bm).unwrap_err().contains("not saved"));
        assert_eq!(
            std::fs::read_to_string(&path).unwrap(),
            "{ this is not json"
        );
    }
}
