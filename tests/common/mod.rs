//! Helpers shared by the integration tests (each test crate includes this module).

use serde_json::Value;

/// A JSON array of three numbers.
pub fn v3(v: &Value) -> Result<[f64; 3], String> {
    let a = v.as_array().ok_or("not a vector")?;
    let x = |i: usize| a.get(i).and_then(|x| x.as_f64()).ok_or("not a number");
    Ok([x(0)?, x(1)?, x(2)?])
}

/// The equilibrium of a `report forces` JSON, computed from its printed
/// external wrench and its contacts' points, forces and moments (never taken
/// from the report): the residual |Σ f_i + F| + |Σ (p_i × f_i + m_i) + M| as
/// one 6-vector norm, and the norm of the external wrench |w|.
pub fn wrench_residual(r: &Value) -> Result<(f64, f64), String> {
    let w = &r["external_wrench"];
    let mut f = v3(&w["force_N"])?;
    let mut m = v3(&w["moment_N_m"])?;
    let wn = (f.iter().chain(&m).map(|x| x * x).sum::<f64>()).sqrt();
    for c in r["contacts"].as_array().into_iter().flatten() {
        let (p, fc, mc) = (
            v3(&c["point_m"])?,
            v3(&c["force_N"])?,
            v3(&c["moment_N_m"])?,
        );
        let cross = [
            p[1] * fc[2] - p[2] * fc[1],
            p[2] * fc[0] - p[0] * fc[2],
            p[0] * fc[1] - p[1] * fc[0],
        ];
        for k in 0..3 {
            f[k] += fc[k];
            m[k] += cross[k] + mc[k];
        }
    }
    let res = (f.iter().chain(&m).map(|x| x * x).sum::<f64>()).sqrt();
    Ok((res, wn))
}
