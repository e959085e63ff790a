//! `touchless config`: print the engine configuration (defaults, or a file's values after
//! checking it) as TOML, a starting point for `--config FILE`.

use clap::Args;

use super::track::ConfigArg;

#[derive(Debug, Args)]
pub struct ConfigArgs {
    #[command(flatten)]
    pub config: ConfigArg,
}

pub fn run(a: ConfigArgs) -> anyhow::Result<()> {
    let c = a.config.load()?;
    outln!("{}", toml::to_string(&c)?.trim_end_matches('\n'));
    Ok(())
}
