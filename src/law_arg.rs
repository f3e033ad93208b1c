//! The control law as a command-line value. Every option that takes a law (`simulate -c`,
//! `run -c`, `sweep --controllers`) parses it with [`LawParser`]: case-insensitively (`-c CNGFTSM`
//! works, as the tables print it), with the possible values and their help listed from the law
//! table, and the one error message of [`amsim_controller::UnknownLaw`].

use amsim_controller::ControllerKind;
use clap::builder::{PossibleValue, TypedValueParser};
use clap::error::ErrorKind;
use std::ffi::OsStr;

/// Parses a law name for clap (`value_parser = LawParser`).
#[derive(Debug, Clone, Copy, Default)]
pub struct LawParser;

impl TypedValueParser for LawParser {
    type Value = ControllerKind;

    fn parse_ref(
        &self,
        cmd: &clap::Command,
        arg: Option<&clap::Arg>,
        value: &OsStr,
    ) -> Result<ControllerKind, clap::Error> {
        let text = value.to_string_lossy();
        text.parse().map_err(|e| {
            let what = arg.map_or_else(|| "the controller".to_string(), |a| format!("'{a}'"));
            clap::Error::raw(
                ErrorKind::InvalidValue,
                format!("invalid value '{text}' for {what}: {e}\n"),
            )
            .with_cmd(cmd)
        })
    }

    fn possible_values(&self) -> Option<Box<dyn Iterator<Item = PossibleValue> + '_>> {
        Some(Box::new(
            ControllerKind::ALL
                .into_iter()
                .map(|k| PossibleValue::new(k.name()).help(k.description())),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Debug, Parser)]
    struct Cli {
        #[arg(short, value_parser = LawParser, default_value_t = ControllerKind::PAPER)]
        controller: ControllerKind,
        #[arg(long, value_parser = LawParser, value_delimiter = ',')]
        many: Vec<ControllerKind>,
    }

    #[test]
    fn every_law_parses_by_name_and_by_label_in_any_case() {
        for k in ControllerKind::ALL {
            for given in [k.name(), k.label(), &k.name().to_ascii_uppercase()] {
                let cli = Cli::try_parse_from(["x", "-c", given]).unwrap();
                assert_eq!(cli.controller, k);
            }
        }
        let cli = Cli::try_parse_from(["x"]).unwrap();
        assert_eq!(cli.controller, ControllerKind::PAPER);
        let all = amsim_controller::law_text!(names, ",").to_ascii_uppercase();
        let cli = Cli::try_parse_from(["x", "--many", &all]).unwrap();
        assert_eq!(cli.many, ControllerKind::ALL);
    }

    #[test]
    fn an_unknown_law_is_named_with_the_choices() {
        let e = Cli::try_parse_from(["x", "-c", "lqr"])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("'lqr'") && e.contains("unknown controller"),
            "{e}"
        );
        for k in ControllerKind::ALL {
            assert!(e.contains(k.name()), "{e}");
        }
    }

    #[test]
    fn the_help_lists_every_law() {
        use clap::CommandFactory;
        let help = Cli::command().render_long_help().to_string();
        for k in ControllerKind::ALL {
            assert!(
                help.contains(k.name()) && help.contains(k.description()),
                "{help}"
            );
        }
    }
}
