//! Contacts as plain text (`calibrate --contacts contacts.csv`): one row a
//! contact, the plate's name and the joint readings latched at the trigger.
//! The header names the columns: `plate`, then every movable joint of the
//! URDF by name (any order), in radians (revolute) or metres (prismatic).
//! An optional `session` column names the session each contact was
//! recorded in (one word; absent: every contact in one session).
//! Lines starting with `#` are comments.

use std::path::Path;

use super::RecordingError;

/// One contact read from the file.
#[derive(Debug, Clone, PartialEq)]
pub struct CsvContact {
    /// Index into `plates` as given to [`read_contacts`].
    pub plate: usize,
    /// Readings in the order of `joints` as given to [`read_contacts`].
    pub q: Vec<f64>,
    /// The `session` column, when there is one.
    pub session: Option<String>,
    /// `time_s`: when it was latched, s from its session's start.
    pub time: Option<f64>,
    /// `payload_kg`: the tool's payload at this contact, kg.
    pub payload_kg: Option<f64>,

    /// Line of the file, from 1.
    pub line: u64,
}

/// Reads `path` against the plate and joint names of the cell; every problem
/// is an error naming the file and line.
pub fn read_contacts(
    path: &Path,
    plates: &[String],
    joints: &[String],
) -> Result<Vec<CsvContact>, RecordingError> {
    let src = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| RecordingError::Read {
        path: src.clone(),
        message: e.to_string(),
    })?;
    parse_contacts(&text, &src, plates, joints)
}

/// The distinct plate names of a contacts file, in order of appearance (for
/// tools that take every plate, such as `planecal fk`).
pub fn plate_names(text: &str, src: &str) -> Result<Vec<String>, RecordingError> {
    let mut reader = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let fail = |message: String| RecordingError::Format {
        path: src.to_string(),
        message,
    };
    let header = reader.headers().map_err(|e| fail(e.to_string()))?.clone();
    let col = header
        .iter()
        .position(|h| h == "plate")
        .ok_or_else(|| fail("no `plate` column".into()))?;
    let mut names: Vec<String> = Vec::new();
    for record in reader.records() {
        let record = record.map_err(|e| fail(e.to_string()))?;
        if let Some(name) = record.get(col)
            && !names.iter().any(|n| n == name)
        {
            names.push(name.to_string());
        }
    }
    Ok(names)
}

/// A `src:line` format error (line 0: the file itself).
pub(super) fn at_line(src: &str, line: u64, message: String) -> RecordingError {
    RecordingError::Format {
        path: if line > 0 {
            format!("{src}:{line}")
        } else {
            src.to_string()
        },
        message,
    }
}

/// `record[c]` as a finite number; `name` says which column in errors.
pub(super) fn finite(
    record: &csv::StringRecord,
    c: usize,
    name: &str,
    (src, line): (&str, u64),
) -> Result<f64, RecordingError> {
    let v: f64 = record[c].parse().map_err(|_| {
        at_line(
            src,
            line,
            format!("{name}: `{}` is not a number", &record[c]),
        )
    })?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(at_line(src, line, format!("{name}: {v} is not finite")))
    }
}

/// The row's session (one word without `@`), when the file has the column.
pub(super) fn session(
    record: &csv::StringRecord,
    col: Option<usize>,
    (src, line): (&str, u64),
) -> Result<Option<String>, RecordingError> {
    match col.map(|c| &record[c]) {
        Some(s) if s.is_empty() || s.contains(char::is_whitespace) || s.contains('@') => {
            Err(at_line(
                src,
                line,
                format!("session `{s}`: expected one word without `@`"),
            ))
        }
        s => Ok(s.map(str::to_string)),
    }
}

/// A CSV reader on `text` (comments `#`, fields trimmed), its header and
/// the header's own line (comments and blank lines may come before it).
pub(super) fn open<'t>(
    text: &'t str,
    src: &str,
) -> Result<(csv::Reader<&'t [u8]>, csv::StringRecord, u64), RecordingError> {
    let mut reader = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let header = reader
        .headers()
        .map_err(|e| at_line(src, 0, e.to_string()))?
        .clone();
    let hl = 1 + text
        .lines()
        .take_while(|l| l.starts_with('#') || l.trim().is_empty())
        .count() as u64;
    Ok((reader, header, hl))
}

/// [`read_contacts`] on text already read; `src` names it in errors.
/// Long: the header's columns, then each row's plate, readings and session, every check with its line.
pub fn parse_contacts(
    text: &str,
    src: &str,
    plates: &[String],
    joints: &[String],
) -> Result<Vec<CsvContact>, RecordingError> {
    let fail = |line: u64, message: String| at_line(src, line, message);
    let (mut reader, header, hl) = open(text, src)?;
    let column = |name: &str| header.iter().position(|h| h == name);
    let plate_col = column("plate").ok_or_else(|| fail(hl, "no `plate` column".into()))?;
    let session_col = column("session");
    let (time_col, payload_col) = (column("time_s"), column("payload_kg"));
    const OPTIONAL: [&str; 4] = ["plate", "session", "time_s", "payload_kg"];
    let joint_cols = joints
        .iter()
        .map(|j| {
            column(j).ok_or_else(|| {
                fail(
                    hl,
                    format!("no column for joint `{j}` (the URDF's joints: {joints:?})"),
                )
            })
        })
        .collect::<Result<Vec<usize>, _>>()?;
    if let Some(extra) = header
        .iter()
        .find(|h| !OPTIONAL.contains(h) && !joints.iter().any(|j| j == h))
    {
        return Err(fail(hl, format!("unknown column `{extra}`")));
    }
    let mut out = Vec::new();
    for record in reader.records() {
        let record = record.map_err(|e| {
            let line = e.position().map_or(0, |p| p.line());
            fail(line, e.to_string())
        })?;
        let line = record.position().map_or(0, |p| p.line());
        let name = &record[plate_col];
        let plate = plates
            .iter()
            .position(|p| p == name)
            .ok_or_else(|| fail(line, format!("plate `{name}` is not in the plates file")))?;
        let q = joint_cols
            .iter()
            .zip(joints)
            .map(|(&c, j)| finite(&record, c, j, (src, line)))
            .collect::<Result<Vec<f64>, _>>()?;
        let session = session(&record, session_col, (src, line))?;
        let number = |col: Option<usize>, name: &str| match col {
            None => Ok(None),
            Some(c) => match record[c].parse::<f64>() {
                Ok(v) if v.is_finite() && v >= 0.0 => Ok(Some(v)),
                _ => Err(fail(
                    line,
                    format!("{name}: `{}` is not a number >= 0", &record[c]),
                )),
            },
        };
        out.push(CsvContact {
            plate,
            q,
            line,
            session,
            time: number(time_col, "time_s")?,
            payload_kg: number(payload_col, "payload_kg")?,
        });
    }
    if out.is_empty() {
        return Err(fail(0, "no contacts".into()));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn columns_follow_the_header_in_any_order() {
        let text = "# a comment\nj2, plate, j1\n0.5, floor, -0.25\n1e-3,wall,2\n";
        let c = parse_contacts(
            text,
            "c.csv",
            &names(&["floor", "wall"]),
            &names(&["j1", "j2"]),
        )
        .unwrap();
        assert_eq!(
            c,
            vec![
                CsvContact {
                    plate: 0,
                    q: vec![-0.25, 0.5],
                    line: 3,
                    session: None,
                    time: None,
                    payload_kg: None,
                },
                CsvContact {
                    plate: 1,
                    q: vec![2.0, 1e-3],
                    line: 4,
                    session: None,
                    time: None,
                    payload_kg: None,
                },
            ]
        );
    }

    #[test]
    fn time_and_payload_columns_are_read_and_checked() {
        let (plates, joints) = (names(&["floor"]), names(&["j1"]));
        let text = "plate,j1,time_s,payload_kg\nfloor,0.5,12.5,2\n";
        let c = parse_contacts(text, "c.csv", &plates, &joints).unwrap();
        assert_eq!((c[0].time, c[0].payload_kg), (Some(12.5), Some(2.0)));
        let bad = "plate,j1,time_s\nfloor,0.5,-1\n";
        let e = parse_contacts(bad, "c.csv", &plates, &joints)
            .unwrap_err()
            .to_string();
        assert!(e.contains("c.csv:2") && e.contains("time_s"), "{e}");
    }

    #[test]
    fn a_session_column_names_each_contacts_session() {
        let text = "plate,session,j1\nfloor,monday,0.5\nfloor,tuesday,0.25\n";
        let c = parse_contacts(text, "c.csv", &names(&["floor"]), &names(&["j1"])).unwrap();
        let s: Vec<Option<&str>> = c.iter().map(|c| c.session.as_deref()).collect();
        assert_eq!(s, vec![Some("monday"), Some("tuesday")]);
    }

    #[test]
    fn bad_rows_name_the_line() {
        let plates = names(&["floor"]);
        let joints = names(&["j1", "j2"]);
        let cases = [
            ("plate,j1,j2\nfloor,1,x\n", "c.csv:2", "`x` is not a number"),
            ("plate,j1,j2\nfloor,1,NaN\n", "c.csv:2", "not finite"),
            (
                "plate,j1,j2\nfloor,1,2\nceiling,1,2\n",
                "c.csv:3",
                "`ceiling`",
            ),
            ("plate,j1,j2\nfloor,1\n", "c.csv:2", "fields"),
            ("plate,j1\nfloor,1\n", "c.csv:1", "`j2`"),
            ("plate,j1,j2,j3\nfloor,1,2,3\n", "c.csv:1", "`j3`"),
            // A header after comments is named at its own line.
            ("# cell A\n# 2026\nplate,j1\nfloor,1\n", "c.csv:3", "`j2`"),
            ("plate,j1,j2\n", "c.csv", "no contacts"),
            (
                "plate,j1,j2,session\nfloor,1,2,a b\n",
                "c.csv:2",
                "session `a b`",
            ),
        ];
        for (text, at, what) in cases {
            let e = parse_contacts(text, "c.csv", &plates, &joints)
                .unwrap_err()
                .to_string();
            assert!(
                e.starts_with(&format!("{at}: ")) && e.contains(what),
                "{text:?}: {e}"
            );
        }
    }
}
