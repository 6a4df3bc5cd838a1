//! Where the shared data are: the folder `shared` beside the workspace
//! (`<workspace>/../shared`), or the folder named by `RIEPBD_SHARED`;
//! `RIEPBD_LETTERS`, older, still names the letters folder itself. A variable
//! that is set is authoritative: the folder beside the workspace is then not
//! looked at, so a wrong setting is reported rather than silently bypassed.
//!
//! This file uses `std` only: the build script of `crates/conformance`
//! includes it (`#[path]`) to decide at build time which data tests run, by
//! the same lookup the tests make at run time.

use std::ffi::OsString;
use std::fmt;
use std::path::{Path, PathBuf};

/// The shared folder, instead of `<workspace>/../shared`.
pub const SHARED_ENV: &str = "RIEPBD_SHARED";
/// The letters folder itself (set before `RIEPBD_SHARED` existed; still honoured).
pub const LETTERS_ENV: &str = "RIEPBD_LETTERS";
/// `1`: missing shared data fail the build of `riepbd-conformance` (for CI);
/// unset, empty or `0`: the tests that need them are ignored.
pub const REQUIRE_ENV: &str = "RIEPBD_REQUIRE_SHARED";
/// Every variable the lookup reads.
pub const ENV_VARS: [&str; 3] = [SHARED_ENV, LETTERS_ENV, REQUIRE_ENV];

/// A data set of the shared folder.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DataSet {
    /// `data/letters`: 2-D handwriting demonstrations, `G.csv` … `Z.csv`.
    Letters,
    /// `reference-robots`: the published URDF descriptions of the robots.
    ReferenceRobots,
}

impl DataSet {
    /// Every data set.
    pub const ALL: [DataSet; 2] = [DataSet::Letters, DataSet::ReferenceRobots];

    /// Its folder inside the shared folder.
    #[must_use]
    pub fn relative_path(self) -> &'static str {
        match self {
            DataSet::Letters => "data/letters",
            DataSet::ReferenceRobots => "reference-robots",
        }
    }

    /// The file whose presence says the folder holds the data set.
    #[must_use]
    pub fn marker(self) -> &'static str {
        match self {
            DataSet::Letters => "G.csv",
            DataSet::ReferenceRobots => "README.md",
        }
    }

    /// The cfg that `riepbd-conformance`'s build script sets when the data
    /// set is found.
    #[must_use]
    pub fn cfg(self) -> &'static str {
        match self {
            DataSet::Letters => "shared_letters",
            DataSet::ReferenceRobots => "shared_reference_robots",
        }
    }

    /// The folder of the data set: the one named by `RIEPBD_LETTERS` (letters
    /// only) or inside the one named by `RIEPBD_SHARED`, when either is set;
    /// otherwise inside `<workspace_root>/../shared`. `env` reads a variable
    /// (`std::env::var_os`, or a stand-in in tests); empty values count as
    /// unset.
    ///
    /// # Errors
    /// [`Missing`], naming every place looked at, when none holds the
    /// data set's [marker](Self::marker).
    pub fn locate(
        self,
        workspace_root: &Path,
        env: impl Fn(&str) -> Option<OsString>,
    ) -> Result<PathBuf, Missing> {
        let var = |name: &str| env(name).filter(|v| !v.is_empty()).map(PathBuf::from);
        let mut looked_at = Vec::new();
        if let (DataSet::Letters, Some(dir)) = (self, var(LETTERS_ENV)) {
            looked_at.push(Candidate {
                path: dir.clone(),
                source: LETTERS_ENV,
                root: dir,
            });
        }
        if let Some(shared) = var(SHARED_ENV) {
            looked_at.push(Candidate {
                path: shared.join(self.relative_path()),
                source: SHARED_ENV,
                root: shared,
            });
        }
        if looked_at.is_empty() {
            let shared = workspace_root
                .parent()
                .map_or_else(|| workspace_root.join(".."), Path::to_path_buf)
                .join("shared");
            looked_at.push(Candidate {
                path: shared.join(self.relative_path()),
                source: "beside the workspace",
                root: shared,
            });
        }
        match looked_at
            .iter()
            .find(|c| c.path.join(self.marker()).is_file())
        {
            Some(found) => Ok(found.path.clone()),
            None => Err(Missing {
                data: self,
                looked_at,
            }),
        }
    }
}

/// A folder looked at for a data set.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Candidate {
    /// The folder.
    pub path: PathBuf,
    /// Where it came from: a variable's name, or `beside the workspace`.
    pub source: &'static str,
    /// The folder it lies in that the variable (or the workspace) names.
    root: PathBuf,
}

/// A data set that is not where it was looked for.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Missing {
    /// The data set.
    pub data: DataSet,
    /// Every folder looked at, in order.
    pub looked_at: Vec<Candidate>,
}

impl Missing {
    /// What cargo should watch (`rerun-if-changed`) to notice the data set
    /// appearing: for each folder looked at, its deepest existing ancestor up
    /// to the folder the variable or the workspace names, or that folder
    /// itself if it does not exist either (cargo then reruns the build script
    /// on every build until it does).
    #[must_use]
    pub fn watch(&self) -> Vec<PathBuf> {
        self.looked_at
            .iter()
            .map(|c| {
                c.path
                    .ancestors()
                    .take_while(|a| a.starts_with(&c.root))
                    .find(|a| a.exists())
                    .unwrap_or(&c.root)
                    .to_path_buf()
            })
            .collect()
    }
}

impl fmt::Display for Missing {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "../shared/{} is missing: no {} in ",
            self.data.relative_path(),
            self.data.marker()
        )?;
        for (i, c) in self.looked_at.iter().enumerate() {
            let sep = if i == 0 { "" } else { ", nor in " };
            write!(f, "{sep}{} ({})", c.path.display(), c.source)?;
        }
        write!(f, "; set {SHARED_ENV} to the shared folder")
    }
}

impl std::error::Error for Missing {}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh folder `<tmp>/riepbd-testkit-<name>-<pid>`, holding a
    /// workspace `ws` and, if `with_letters`, `shared/data/letters/G.csv`
    /// beside it.
    fn tree(name: &str, with_letters: bool) -> PathBuf {
        let top =
            std::env::temp_dir().join(format!("riepbd-testkit-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&top);
        std::fs::create_dir_all(top.join("ws")).unwrap();
        if with_letters {
            let letters = top.join("shared/data/letters");
            std::fs::create_dir_all(&letters).unwrap();
            std::fs::write(letters.join("G.csv"), "demo,t,x,y\n").unwrap();
        }
        top
    }

    fn no_env(_: &str) -> Option<OsString> {
        None
    }

    #[test]
    fn the_shared_folder_beside_the_workspace_is_found() {
        let top = tree("beside", true);
        let found = DataSet::Letters.locate(&top.join("ws"), no_env).unwrap();
        assert_eq!(found, top.join("shared/data/letters"));
        let missing = DataSet::ReferenceRobots
            .locate(&top.join("ws"), no_env)
            .unwrap_err();
        let text = missing.to_string();
        assert!(
            text.starts_with("../shared/reference-robots is missing: no README.md in ")
                && text.contains(&top.join("shared/reference-robots").display().to_string())
                && text.contains("(beside the workspace)")
                && text.ends_with("set RIEPBD_SHARED to the shared folder"),
            "{text}"
        );
        // The deepest existing folder is watched: `shared` exists.
        assert_eq!(missing.watch(), [top.join("shared")]);
        std::fs::remove_dir_all(&top).unwrap();
    }

    #[test]
    fn a_variable_that_is_set_is_the_only_place_looked_at() {
        let top = tree("variables", true);
        let elsewhere = top.join("elsewhere");
        let env = |name: &str| (name == SHARED_ENV).then(|| elsewhere.clone().into_os_string());
        let missing = DataSet::Letters.locate(&top.join("ws"), env).unwrap_err();
        assert_eq!(missing.looked_at.len(), 1);
        assert_eq!(missing.looked_at[0].source, SHARED_ENV);
        // Nothing under `elsewhere` exists: it is watched itself.
        assert_eq!(missing.watch(), std::slice::from_ref(&elsewhere));
        // RIEPBD_LETTERS names the letters folder and comes first.
        let letters = top.join("shared/data/letters");
        let env = |name: &str| match name {
            LETTERS_ENV => Some(letters.clone().into_os_string()),
            SHARED_ENV => Some(elsewhere.clone().into_os_string()),
            _ => None,
        };
        assert_eq!(DataSet::Letters.locate(&top.join("ws"), env), Ok(letters));
        // An empty variable counts as unset.
        let env = |_: &str| Some(OsString::new());
        assert!(DataSet::Letters.locate(&top.join("ws"), env).is_ok());
        std::fs::remove_dir_all(&top).unwrap();
    }
}
