//! Mesh collision geometry: `package://` and relative file names resolved to
//! files, STL / OBJ / COLLADA read through `mesh-loader`, each mesh reduced to
//! its convex hull (the form parry collides fastest). Only the physics sim
//! reads meshes; the identification never needs them.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use nalgebra::{Point3, Vector3};
use rapier3d_f64::parry::math::Vector as PVector;
use rapier3d_f64::parry::transformation::try_convex_hull;

use super::chain::{Chain, Hull, Shape};

/// Where `package://NAME/...` URIs point, in the order they are consulted:
/// explicit entries (the scene's `[robot] package_paths`, then
/// `--package-path`, later ones winning), `ROS_PACKAGE_PATH`, and a folder
/// NAME holding a `package.xml` at or above the URDF's folder.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PackagePaths {
    pub explicit: BTreeMap<String, PathBuf>,
    /// `ROS_PACKAGE_PATH`'s entries (taken from the environment by the binary).
    pub ros_package_path: Vec<PathBuf>,
}

impl PackagePaths {
    /// `ROS_PACKAGE_PATH` as the process sees it.
    pub fn with_environment(mut self) -> Self {
        if let Some(v) = std::env::var_os("ROS_PACKAGE_PATH") {
            self.ros_package_path = std::env::split_paths(&v)
                .filter(|p| !p.as_os_str().is_empty())
                .collect();
        }
        self
    }

    fn package(&self, name: &str, urdf_dir: &Path) -> Option<PathBuf> {
        if let Some(p) = self.explicit.get(name) {
            return Some(p.clone());
        }
        let is_package = |d: &Path| d.join("package.xml").is_file();
        for root in &self.ros_package_path {
            if root.file_name().is_some_and(|n| n == name) && is_package(root) {
                return Some(root.clone());
            }
            let below = root.join(name);
            if is_package(&below) {
                return Some(below);
            }
        }
        let start = std::fs::canonicalize(urdf_dir).unwrap_or_else(|_| urdf_dir.to_path_buf());
        for dir in start.ancestors() {
            if dir.file_name().is_some_and(|n| n == name) && is_package(dir) {
                return Some(dir.to_path_buf());
            }
            let below = dir.join(name);
            if is_package(&below) {
                return Some(below);
            }
        }
        None
    }

    /// The file a URDF mesh `filename` names: `package://NAME/REST`,
    /// `file://ABS`, or a path relative to the URDF's folder.
    pub fn resolve(&self, filename: &str, urdf_dir: &Path) -> Result<PathBuf, String> {
        if let Some(rest) = filename.strip_prefix("package://") {
            let (name, rel) = rest.split_once('/').unwrap_or((rest, ""));
            let root = self.package(name, urdf_dir).ok_or_else(|| {
                format!(
                    "package `{name}` not found (set [robot] package_paths = {{ {name} = \"DIR\" }} in the scene, --package-path {name}=DIR, or ROS_PACKAGE_PATH)"
                )
            })?;
            return Ok(root.join(rel));
        }
        if let Some(abs) = filename.strip_prefix("file://") {
            return Ok(PathBuf::from(abs));
        }
        Ok(urdf_dir.join(filename))
    }
}

/// A hull this much larger than its mesh (mesh volume / hull volume) is noted.
pub const COARSE: f64 = 0.5;

/// Reads a mesh file and returns the convex hull of its vertices, scaled.
pub fn hull_of_file(path: &Path, scale: &Vector3<f64>) -> Result<Hull, String> {
    let scene = mesh_loader::Loader::default()
        .merge_meshes(true)
        .load(path)
        .map_err(|e| format!("{}: {}", path.display(), one_line(&e.to_string())))?;
    let mesh = scene.meshes.into_iter().next().unwrap_or_default();
    let vertices: Vec<Vector3<f64>> = mesh
        .vertices
        .iter()
        .map(|v| Vector3::new(v[0] as f64, v[1] as f64, v[2] as f64).component_mul(scale))
        .collect();
    if let Some(v) = vertices.iter().find(|v| !v.iter().all(|c| c.is_finite())) {
        return Err(format!("{}: non-finite vertex {v:?}", path.display()));
    }
    let pts: Vec<PVector> = vertices
        .iter()
        .map(|v| PVector::new(v.x, v.y, v.z))
        .collect();
    let (hull, faces) = try_convex_hull(&pts).map_err(|e| {
        format!(
            "{}: no convex hull of its {} vertices ({e:?}; a flat or empty mesh?)",
            path.display(),
            pts.len()
        )
    })?;
    if hull.len() < 4 {
        return Err(format!("{}: the mesh has no volume", path.display()));
    }
    let points: Vec<Point3<f64>> = hull.iter().map(|p| Point3::new(p.x, p.y, p.z)).collect();
    let hull_volume = volume(&points, &faces);
    let mesh_volume = volume(
        &vertices
            .iter()
            .map(|v| Point3::from(*v))
            .collect::<Vec<_>>(),
        &mesh.faces,
    );
    let fill = (hull_volume > 0.0 && mesh_volume > 0.0 && mesh_volume <= hull_volume * 1.001)
        .then(|| mesh_volume / hull_volume);
    Ok(Hull {
        points,
        faces,
        fill,
    })
}

/// Signed volume of a closed triangle mesh (divergence theorem), m³; its
/// magnitude for either winding.
fn volume(points: &[Point3<f64>], faces: &[[u32; 3]]) -> f64 {
    let mut v = 0.0;
    for f in faces {
        let [a, b, c] = f.map(|i| {
            points
                .get(i as usize)
                .map_or(Vector3::zeros(), |p| p.coords)
        });
        v += a.dot(&b.cross(&c));
    }
    (v / 6.0).abs()
}

fn one_line(msg: &str) -> String {
    msg.split_whitespace().collect::<Vec<_>>().join(" ")
}

impl Chain {
    /// Every mesh collision replaced by its convex hull, read from the files
    /// `packages` and the URDF's folder resolve. All problems are listed, each
    /// naming its link.
    pub fn with_mesh_hulls(
        &self,
        urdf_dir: &Path,
        packages: &PackagePaths,
    ) -> Result<Chain, Vec<String>> {
        self.with_mesh_hulls_noted(urdf_dir, packages)
            .map(|(c, _)| c)
    }

    /// [`Chain::with_mesh_hulls`], and a note for every hull far larger than
    /// its mesh (fill below [`COARSE`]): there the arm collides early.
    pub fn with_mesh_hulls_noted(
        &self,
        urdf_dir: &Path,
        packages: &PackagePaths,
    ) -> Result<(Chain, Vec<String>), Vec<String>> {
        let mut notes = Vec::new();
        let mut chain = self.clone();
        let mut problems = Vec::new();
        for link in &mut chain.links {
            for c in &mut link.collisions {
                if let Shape::Mesh {
                    filename,
                    scale,
                    hull,
                } = &mut c.shape
                {
                    let loaded = packages
                        .resolve(filename, urdf_dir)
                        .and_then(|p| hull_of_file(&p, scale));
                    match loaded {
                        Ok(h) => {
                            if let Some(f) = h.fill.filter(|&f| f < COARSE) {
                                notes.push(format!(
                                    "link `{}`: the convex hull of {filename} is {:.1}x the mesh's volume: collisions there are conservative (a convex decomposition would be tighter)",
                                    link.name,
                                    1.0 / f
                                ));
                            }
                            *hull = Some(h)
                        }
                        Err(e) => {
                            problems.push(format!("link `{}`: mesh {filename}: {e}", link.name))
                        }
                    }
                }
            }
        }
        if problems.is_empty() {
            Ok((chain, notes))
        } else {
            Err(problems)
        }
    }
}

#[cfg(test)]
#[path = "mesh_tests.rs"]
mod tests;
