//! Names that become file names (systems in plot files, robots and plan ids in reference files).

/// The longest name accepted.
pub const MAX_NAME_LENGTH: usize = 64;

/// Accepts 1 to [`MAX_NAME_LENGTH`] ASCII letters, digits, `_`, `-` and `.`, starting with a letter
/// or a digit: no path separator, no `..`, nothing a shell or a file system treats specially.
pub fn check_name(name: &str) -> Result<(), NameError> {
    let valid_start = name
        .chars()
        .next()
        .is_some_and(|c| c.is_ascii_alphanumeric());
    let valid_chars = name
        .chars()
        .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'));
    if name.len() <= MAX_NAME_LENGTH && valid_start && valid_chars {
        Ok(())
    } else {
        Err(NameError {
            name: name.chars().take(MAX_NAME_LENGTH).collect(),
        })
    }
}

/// The first name that `names` lists a second time, if any.
pub fn first_repeated<S: AsRef<str>>(names: &[S]) -> Option<&str> {
    names
        .iter()
        .enumerate()
        .find(|(i, name)| names[..*i].iter().any(|n| n.as_ref() == name.as_ref()))
        .map(|(_, name)| name.as_ref())
}

/// A name outside the documented character set (the name is cut to [`MAX_NAME_LENGTH`] characters).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("name {name:?} is not allowed: use 1 to {MAX_NAME_LENGTH} ASCII letters, digits, `_`, `-` or `.`, starting with a letter or digit")]
pub struct NameError {
    pub name: String,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_that_could_leave_a_folder_are_refused() {
        for good in ["t", "s1", "parrot_simulator", "crazyflie-2.1", "A9"] {
            assert!(check_name(good).is_ok(), "{good}");
        }
        assert_eq!(first_repeated(&["a", "b", "c"]), None);
        assert_eq!(first_repeated(&["a", "b", "b", "a"]), Some("b"));
        assert_eq!(first_repeated::<&str>(&[]), None);
        let long = "a".repeat(MAX_NAME_LENGTH + 1);
        for bad in [
            "",
            "..",
            ".hidden",
            "x/../../escape",
            "a\\b",
            "a b",
            "é",
            "-x",
            &long,
        ] {
            assert!(check_name(bad).is_err(), "{bad}");
        }
    }
}
