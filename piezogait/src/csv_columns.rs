//! Finding a run's CSV columns by header name (issue 17, [`ipc_types::columns`]): columns
//! added later do not move what is read, and an output column is found by its stem whatever
//! the run's output unit (`error_` finds `error_rad` or `error_1`).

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
}

/// The cells of one CSV row.
pub fn cells(line: &str) -> Vec<&str> {
    line.split(',').collect()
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
    }
}
