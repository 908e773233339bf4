//! `shearband check`: a preset validated, and what it derives (or the resolved preset as
//! TOML).

use shearband::params::Params;

#[derive(clap::Args)]
pub struct CheckArgs {
    /// Preset name (built in, or presets/NAME.toml) or path to a TOML preset.
    #[arg(default_value = "teaching")]
    preset: String,
    /// Print the resolved preset as TOML instead (a file `run --preset` accepts).
    #[arg(long)]
    print: bool,
}

/// The kc values of the paper's Table I, for the Bond number estimates.
const PAPER_KCS: [f64; 9] = [0.0, 5.0, 10.0, 25.0, 33.0, 50.0, 75.0, 100.0, 200.0];

pub fn check(a: CheckArgs) -> anyhow::Result<()> {
    let params = Params::load(&a.preset)?;
    if a.print {
        print!("{}", params.to_toml());
        return Ok(());
    }
    let d = params.derived();
    println!("preset {} is valid", params.name);
    println!("particles (estimated): {}", d.particle_count);
    println!(
        "radii: a0 = {:.3e} m, a_min = {:.3e} m, a_max = {:.3e} m",
        d.mean_radius, d.min_radius, d.max_radius
    );
    println!("contact law (scaled, SI): {}", d.law.describe());
    println!(
        "time step: dt = {:.3e} s = t_c/{}, t_c = {:.3e} s, stability limit {:.3e} s = t_c/{:.2}",
        d.dt,
        params.time.dt_fraction,
        d.contact_duration,
        d.dt_limit,
        d.contact_duration / d.dt_limit
    );
    let steps = (params.drive.duration / d.dt).ceil();
    println!(
        "cost: {:.3e} steps, {:.3e} particle-steps for {} s of shear",
        steps,
        steps * d.particle_count as f64,
        params.drive.duration
    );
    let (mean_force, inertial) = params.estimates();
    println!(
        "estimates: mean contact force near the bottom {mean_force:.3e} N, \
         inertial number at the top of the band {inertial:.1e}"
    );
    let bo: Vec<String> = PAPER_KCS
        .iter()
        .map(|&kc| {
            let mut p = params.clone();
            p.material.kc = kc;
            let bo =
                shearband::measure::stats::global_bond_number(&p.law(), d.mean_radius, mean_force);
            format!("{kc}:{bo:.2}")
        })
        .collect();
    println!("Bond number estimate per kc (eq. 4): {}", bo.join(" "));
    for w in params.warnings() {
        println!("warning: {w}");
    }
    Ok(())
}
