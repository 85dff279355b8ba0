//! Points measured by a laser tracker (or a CMM) as plain text
//! (`calibrate --points points.csv`): one row a measurement, the joint
//! readings at which the arm held still and the point the tracker measured
//! there, in the tracker's own frame. The header names the columns: every
//! movable joint of the URDF by name (any order; radians, or metres for
//! prismatic joints), `x_m`, `y_m`, `z_m` (the measured reflector centre,
//! m) and optionally `session` (one word, as in a contacts file: the
//! session whose loads the arm carried). Lines starting with `#` are
//! comments. The tracker's frame and the reflector's place on the tool are
//! not needed: they are fitted, as a tracker protocol fits them.

use super::RecordingError;
use super::contacts_csv::{at_line, finite, open, session};

/// One measured point.
#[derive(Debug, Clone, PartialEq)]
pub struct CsvPoint {
    /// Readings in the order of `joints` as given to [`parse_points`].
    pub q: Vec<f64>,
    /// The measured point, tracker frame, m.
    pub point: [f64; 3],
    /// The `session` column, when there is one.
    pub session: Option<String>,
    /// Line of the file, from 1.
    pub line: u64,
}

/// Reads a points file; every problem is an error naming the file and line.
pub fn read_points(
    path: &std::path::Path,
    joints: &[String],
) -> Result<Vec<CsvPoint>, RecordingError> {
    let src = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| RecordingError::Read {
        path: src.clone(),
        message: e.to_string(),
    })?;
    parse_points(&text, &src, joints)
}

/// [`read_points`] on text already read; `src` names it in errors.
/// Long: the header's columns, then each row's numbers and session, every check with its line.
pub fn parse_points(
    text: &str,
    src: &str,
    joints: &[String],
) -> Result<Vec<CsvPoint>, RecordingError> {
    let fail = |line: u64, message: String| at_line(src, line, message);
    let (mut reader, header, hl) = open(text, src)?;
    let column = |name: &str| header.iter().position(|h| h == name);
    const XYZ: [&str; 3] = ["x_m", "y_m", "z_m"];
    let named = |names: &[String], what: &str| {
        names
            .iter()
            .map(|j| column(j).ok_or_else(|| fail(hl, format!("no column for {what} `{j}`"))))
            .collect::<Result<Vec<usize>, _>>()
    };
    let joint_cols = named(joints, "joint")?;
    let xyz: Vec<String> = XYZ.iter().map(|s| s.to_string()).collect();
    let point_cols = named(&xyz, "the measured point")?;
    let session_col = column("session");
    if let Some(extra) = header
        .iter()
        .find(|h| *h != "session" && !XYZ.contains(h) && !joints.iter().any(|j| j == h))
    {
        return Err(fail(
            hl,
            format!(
                "unknown column `{extra}` (the URDF's joints: {joints:?}, then x_m, y_m, z_m and an optional session)"
            ),
        ));
    }
    let mut out = Vec::new();
    for record in reader.records() {
        let record = record.map_err(|e| {
            let line = e.position().map_or(0, |p| p.line());
            fail(line, e.to_string())
        })?;
        let line = record.position().map_or(0, |p| p.line());
        let number = |c: usize, name: &str| finite(&record, c, name, (src, line));
        let q = joint_cols
            .iter()
            .zip(joints)
            .map(|(&c, j)| number(c, j))
            .collect::<Result<Vec<f64>, _>>()?;
        let p = point_cols
            .iter()
            .zip(XYZ)
            .map(|(&c, n)| number(c, n))
            .collect::<Result<Vec<f64>, _>>()?;
        let session = session(&record, session_col, (src, line))?;
        out.push(CsvPoint {
            q,
            point: [p[0], p[1], p[2]],
            session,
            line,
        });
    }
    if out.len() < 8 {
        return Err(fail(
            0,
            format!(
                "{} point(s): a tracker check needs at least 8 (its frame and reflector, 9 unknowns, are fitted on half of them)",
                out.len()
            ),
        ));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn joints() -> Vec<String> {
        vec!["j1".into(), "j2".into()]
    }

    fn rows(n: usize) -> String {
        (0..n)
            .map(|i| format!("{}, 0.5, 1.0, 2.0, {i}.5\n", i as f64 * 0.1))
            .collect()
    }

    #[test]
    fn columns_follow_the_header_and_sessions_are_optional() {
        let text = format!("# tracker\nj1, j2, x_m, y_m, z_m\n{}", rows(8));
        let p = parse_points(&text, "p.csv", &joints()).unwrap();
        assert_eq!(p.len(), 8);
        assert_eq!(p[1].q, vec![0.1, 0.5]);
        assert_eq!(p[1].point, [1.0, 2.0, 1.5]);
        assert_eq!(p[0].line, 3);
        assert_eq!(p[0].session, None);
    }

    #[test]
    fn bad_rows_name_the_file_and_line() {
        let bad = |text: &str| {
            parse_points(text, "p.csv", &joints())
                .unwrap_err()
                .to_string()
        };
        let e = bad(&format!("j1, j2, x_m, y_m\n{}", rows(8)));
        assert!(e.contains("z_m"), "{e}");
        let e = bad(&format!(
            "j1, j2, x_m, y_m, z_m\n{}0, nan, 1, 2, 3\n",
            rows(8)
        ));
        assert!(e.contains("p.csv:10") && e.contains("j2"), "{e}");
        let e = bad(&format!("j1, j2, x_m, y_m, z_m, w\n{}", rows(8)));
        assert!(e.contains("unknown column `w`"), "{e}");
        let e = bad(&format!("j1, j2, x_m, y_m, z_m\n{}", rows(3)));
        assert!(e.contains("at least 8"), "{e}");
        let e = bad(&format!("session, j1, j2, x_m, y_m, z_m\na b, {}", rows(8)));
        assert!(e.contains("one word"), "{e}");
    }
}
