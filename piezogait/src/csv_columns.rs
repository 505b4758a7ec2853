//! Finding a CSV's columns by header name (issue 17, [`ipc_types::columns`]): columns added
//! later do not move what is read, and an output column is found by its stem whatever the
//! run's output unit (`error_` finds `error_rad` or `error_1`). Every in-repo reader of a
//! CSV goes through [`Header`]; a column it needs and does not find is a [`MissingColumn`].

/// A column a reader needs that the file's header does not have.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{file}: no column {column} (its header: {header:?})")]
pub struct MissingColumn {
    /// The file, as the reader names it (`samples.csv`, or a path).
    pub file: String,
    /// The column looked for (`truth_<u>` for an output column: `truth_rad` or `truth_1`).
    pub column: String,
    /// The header line found.
    pub header: String,
}

/// The header line of a CSV text, split.
pub struct Header<'a>(Vec<&'a str>);

impl<'a> Header<'a> {
    /// The first line of `csv`.
    pub fn of(csv: &'a str) -> Self {
        Header(csv.lines().next().unwrap_or("").split(',').collect())
    }

    /// The column named `name`.
    pub fn at(&self, name: &str) -> Option<usize> {
        self.0.iter().position(|h| *h == name)
    }

    /// The output column `<stem><unit>` for either output unit (`stem` ends with `_`).
    pub fn output(&self, stem: &str) -> Option<usize> {
        use ipc_types::columns::OutputUnit as U;
        [U::Rad, U::Normalised]
            .into_iter()
            .find_map(|u| self.at(&format!("{stem}{}", u.suffix())))
    }

    /// [`Self::at`], or the error naming `file` and the column.
    pub fn require(&self, file: &str, name: &str) -> Result<usize, MissingColumn> {
        self.at(name)
            .ok_or_else(|| self.missing(file, name.to_owned()))
    }

    /// [`Self::output`], or the error naming `file` and `<stem><u>`.
    pub fn require_output(&self, file: &str, stem: &str) -> Result<usize, MissingColumn> {
        self.output(stem)
            .ok_or_else(|| self.missing(file, format!("{stem}<u> ({stem}rad or {stem}1)")))
    }

    /// Every column of `names`, in that order, or the error for the first one missing.
    pub fn require_all<const N: usize>(
        &self,
        file: &str,
        names: [&str; N],
    ) -> Result<[usize; N], MissingColumn> {
        let mut out = [0; N];
        for (o, n) in out.iter_mut().zip(names) {
            *o = self.require(file, n)?;
        }
        Ok(out)
    }

    fn missing(&self, file: &str, column: String) -> MissingColumn {
        MissingColumn {
            file: file.to_owned(),
            column,
            header: self.0.join(","),
        }
    }
}

/// Serialises an output unit as its column suffix (`"rad"`, `"1"`), as JSON reports beside a
/// CSV name it (`#[serde(serialize_with = "crate::csv_columns::unit_suffix")]`).
pub fn unit_suffix<S: serde::Serializer>(
    u: &ipc_types::columns::OutputUnit,
    s: S,
) -> Result<S::Ok, S::Error> {
    s.serialize_str(u.suffix())
}

/// The cells of one CSV row.
pub fn cells(line: &str) -> Vec<&str> {
    line.split(',').collect()
}

/// A cell that is not the number a reader needs.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("column {column} ({cell:?}) is not a number")]
pub struct BadCell {
    /// The column, counted from 1 as spreadsheets do.
    pub column: usize,
    pub cell: String,
}

/// The cells of `line` at `cols` (from [`Header::require_all`]), as numbers (`NaN` reads as
/// NaN, an empty or absent cell is an error).
pub fn numbers<const N: usize>(line: &str, cols: [usize; N]) -> Result<[f64; N], BadCell> {
    let cells = cells(line);
    let mut out = [0.0; N];
    for (o, c) in out.iter_mut().zip(cols) {
        let cell = cells.get(c).copied().unwrap_or("");
        *o = cell.parse().map_err(|_| BadCell {
            column: c + 1,
            cell: cell.to_owned(),
        })?;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_by_name_and_by_output_stem() {
        let h = Header::of("leg,joint,joint_index,error_1\n0,joint0,0,1e-3\n");
        assert_eq!((h.at("joint_index"), h.at("error")), (Some(2), None));
        assert_eq!(h.output("error_"), Some(3));
        assert_eq!(Header::of("truth_rad").output("truth_"), Some(0));
        assert_eq!(Header::of("truth_v").output("truth_"), None);
        assert_eq!(h.require_all("x.csv", ["error_1", "leg"]), Ok([3, 0]));
    }

    #[test]
    fn a_missing_column_names_the_file_the_column_and_the_header() {
        let h = Header::of("time_s,leg,joint,joint_index,level\n");
        let e = h.require("edges.csv", "period_s").unwrap_err();
        assert_eq!(
            e.to_string(),
            "edges.csv: no column period_s (its header: \"time_s,leg,joint,joint_index,level\")"
        );
        let e = h.require_all("edges.csv", ["time_s", "lvl"]).unwrap_err();
        assert_eq!(e.column, "lvl");
        let e = h.require_output("samples.csv", "truth_").unwrap_err();
        assert!(e.to_string().contains("truth_rad or truth_1"), "{e}");
    }

    #[test]
    fn numbers_at_columns() {
        assert_eq!(numbers("1.5,lift,0,NaN", [2, 0]), Ok([0.0, 1.5]));
        assert!(numbers("1.5,lift,0,NaN", [3]).unwrap()[0].is_nan());
        let e = numbers("1.5,lift,0", [1]).unwrap_err();
        assert_eq!(e.to_string(), "column 2 (\"lift\") is not a number");
        assert_eq!(numbers("1.5", [4]).unwrap_err().column, 5);
    }
}
