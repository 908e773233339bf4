//! `shearband contact`: the force-overlap curve of one contact as CSV (Fig. 1 of the paper).

use anyhow::{Context, bail};
use shearband::contact::{Law, Linear, Luding, Model, force_overlap_curve};

#[derive(clap::Args)]
pub struct ContactArgs {
    /// Loading stiffness k1 [N/m].
    #[arg(long, default_value_t = 100.0)]
    k1: f64,
    /// Limit unloading stiffness kp [N/m].
    #[arg(long, default_value_t = 500.0)]
    kp: f64,
    /// Adhesion stiffness kc [N/m].
    #[arg(long, default_value_t = 50.0)]
    kc: f64,
    /// Plasticity depth φf (δmax^p = kp/(kp − k1)·φf·d_eff).
    #[arg(long = "phi-f", default_value_t = 0.05)]
    phi_f: f64,
    /// Contact law: `luding` (Fig. 1 of the paper) or `linear` (spring-dashpot of
    /// stiffness k1; kp, kc and φf unused).
    #[arg(long, default_value = "luding")]
    model: Model,
    /// Radius of both particles \[m\].
    #[arg(long, default_value_t = 1.1e-3)]
    radius: f64,
    /// Overlap turning points in units of δmax^p, comma separated.
    #[arg(long, default_value = "0,1,0.3,0.8,-0.1", allow_hyphen_values = true)]
    path: String,
    /// Samples per leg.
    #[arg(long, default_value_t = 200)]
    samples: usize,
}

pub fn contact(a: ContactArgs) -> anyhow::Result<()> {
    let ContactArgs {
        k1,
        kp,
        kc,
        phi_f,
        radius,
        ..
    } = a;
    let points: Vec<f64> = a
        .path
        .split(',')
        .map(|s| s.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .with_context(|| format!("--path {:?}: expected comma-separated numbers", a.path))?;
    if points.len() < 2 {
        bail!("--path needs at least two turning points");
    }
    if !(k1 > 0.0 && kp >= k1 && kc >= 0.0 && phi_f > 0.0 && phi_f <= 1.0 && radius > 0.0) {
        bail!(
            "need k1 > 0, kp >= k1, kc >= 0, 0 < phi-f <= 1, radius > 0 \
             (got k1={k1}, kp={kp}, kc={kc}, phi-f={phi_f}, radius={radius})"
        );
    }
    // Only the normal force is drawn: no damping, no tangential spring.
    let law = match a.model {
        Model::Luding => Law::from(Luding {
            k1,
            kp,
            kc,
            phi_f,
            gamma_n: 0.0,
            kt: 0.0,
            gamma_t: 0.0,
            mu: 0.0,
        }),
        Model::Linear => Law::from(Linear {
            k: k1,
            gamma_n: 0.0,
            kt: 0.0,
            gamma_t: 0.0,
            mu: 0.0,
        }),
    };
    println!("delta_m,force_n");
    for (d, f) in force_overlap_curve(&law, radius, &points, a.samples) {
        println!("{d:.9e},{f:.9e}");
    }
    Ok(())
}
