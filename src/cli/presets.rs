//! `shearband presets`: the built-in presets, one line each.

use shearband::params::Params;

pub fn presets() -> anyhow::Result<()> {
    for (name, _) in shearband::presets::BUILT_IN {
        println!("{}", shearband::presets::summary(&Params::load(name)?));
    }
    Ok(())
}
