//! The spec with synthesised gains, as TOML: the user's file with
//! `[adaptation] gamma` and every `[[step]]`'s `g`, `eps1`, `eps2`, `c_phi`,
//! `c_theta` replaced in place (comments and every other section kept as
//! written) and `[controller] sample_time` set to the sample time the gains
//! were synthesised for. The result is read back and compared with the
//! synthesised design before it is returned, so what is written is what was
//! checked.

use toml_edit::{DocumentMut, Item, Table, Value};

use super::gains::OwnedStep;
use arc_codegen::spec::Spec;

/// `v` as a TOML float literal that reads back to exactly `v`.
fn float(v: f64) -> Result<Value, String> {
    format!("{v:e}")
        .parse::<Value>()
        .map_err(|e| format!("cannot write {v} as TOML: {e}"))
}

fn floats(v: &[f64]) -> Result<Value, String> {
    let items: Vec<String> = v.iter().map(|x| format!("{x:e}")).collect();
    format!("[{}]", items.join(", "))
        .parse::<Value>()
        .map_err(|e| format!("cannot write a list as TOML: {e}"))
}

/// Replace `table[key]` by `new`, keeping the old value's comments and spacing.
fn set(table: &mut Table, key: &str, mut new: Value) {
    if let Some(old) = table.get(key).and_then(Item::as_value) {
        *new.decor_mut() = old.decor().clone();
    }
    table.insert(key, Item::Value(new));
}

/// `src` (the user's spec) with `gamma`, `steps` and `sample_time` in place,
/// preceded by `header` (comment lines). Errors if `src` is not the spec's
/// shape or the result does not read back to the same gains.
pub fn rewrite(
    src: &str,
    header: &str,
    gamma: &[f64],
    steps: &[OwnedStep],
    sample_time: f64,
) -> Result<String, String> {
    let mut doc: DocumentMut = src.parse().map_err(|e| format!("the spec as TOML: {e}"))?;
    let adaptation = doc
        .get_mut("adaptation")
        .and_then(Item::as_table_mut)
        .ok_or("the spec has no [adaptation] table")?;
    set(adaptation, "gamma", floats(gamma)?);
    let tables = doc
        .get_mut("step")
        .and_then(Item::as_array_of_tables_mut)
        .ok_or("the spec has no [[step]] tables")?;
    if tables.len() != steps.len() {
        return Err(format!(
            "the spec has {} [[step]] tables, the synthesis {}",
            tables.len(),
            steps.len()
        ));
    }
    for (t, st) in tables.iter_mut().zip(steps) {
        set(t, "g", float(st.g)?);
        set(t, "eps1", float(st.eps1)?);
        set(t, "eps2", float(st.eps2)?);
        set(t, "c_phi", floats(&st.c_phi)?);
        if !st.c_theta.is_empty() {
            set(t, "c_theta", floats(&st.c_theta)?);
        }
    }
    if doc.get("controller").is_none() {
        doc.insert("controller", Item::Table(Table::new()));
    }
    let controller = doc
        .get_mut("controller")
        .and_then(Item::as_table_mut)
        .ok_or("[controller] is not a table")?;
    set(controller, "sample_time", float(sample_time)?);
    let out = format!("{header}{doc}");
    // Read back: the written gains must be exactly the synthesised ones.
    let back = Spec::parse(&out).map_err(|e| format!("the rewritten spec does not load: {e}"))?;
    let d = &back.design;
    let same = d.gamma() == gamma
        && steps.iter().enumerate().all(|(k, st)| {
            let g = d.step(k + 1);
            g.g == st.g
                && g.eps1 == st.eps1
                && g.eps2 == st.eps2
                && g.c_phi[..st.c_phi.len()] == st.c_phi[..]
                && (st.c_theta.is_empty() || g.c_theta[..st.c_theta.len()] == st.c_theta[..])
        });
    if !same {
        return Err("the rewritten spec reads back to other gains (internal error)".into());
    }
    Ok(out)
}

/// `src` with its input `u` expressed in a unit `k` times smaller (`u' = k u`):
/// the `b` entries (θ indices `n ..= n + m`) of `[adaptation] theta_min`,
/// `theta_max`, `theta_init`, `rate_max`, `[simulation] theta_true` and
/// `[estimator] rate` (θ per second) divided by `k` (`estimator.p0`,
/// `p_max` and `pull` keep their values: `P(0) = p0·θ_M²` follows θ_M), `[controller] u_max` multiplied by `k` and `input_scale`
/// (1 when absent) multiplied by `k`; the same plant, comments and every
/// other value kept. Errors if a list entry is not a number.
pub fn rescale_input(src: &str, n: usize, m: usize, k: f64) -> Result<String, String> {
    let mut doc: DocumentMut = src.parse().map_err(|e| format!("the spec as TOML: {e}"))?;
    let b = n..=n + m;
    let scale_list = |table: &mut Table, key: &str| -> Result<(), String> {
        let Some(old) = table.get(key).and_then(Item::as_array) else {
            return Ok(());
        };
        let mut v = Vec::with_capacity(old.len());
        for (j, x) in old.iter().enumerate() {
            let f = x
                .as_float()
                .or_else(|| x.as_integer().map(|i| i as f64))
                .ok_or_else(|| format!("{key}[{j}] is not a number"))?;
            v.push(if b.contains(&j) { f / k } else { f });
        }
        set(table, key, floats(&v)?);
        Ok(())
    };
    if let Some(t) = doc.get_mut("adaptation").and_then(Item::as_table_mut) {
        for key in ["theta_min", "theta_max", "theta_init", "rate_max"] {
            scale_list(t, key)?;
        }
    }
    if let Some(t) = doc.get_mut("simulation").and_then(Item::as_table_mut) {
        scale_list(t, "theta_true")?;
    }
    if let Some(t) = doc.get_mut("estimator").and_then(Item::as_table_mut) {
        scale_list(t, "rate")?;
    }
    if doc.get("controller").is_none() {
        doc.insert("controller", Item::Table(Table::new()));
    }
    if let Some(t) = doc.get_mut("controller").and_then(Item::as_table_mut) {
        // The unit factors compound: a spec already in a scaled unit keeps
        // the product.
        let before = t
            .get("input_scale")
            .and_then(Item::as_value)
            .and_then(|v| v.as_float().or_else(|| v.as_integer().map(|i| i as f64)))
            .unwrap_or(1.0);
        set(t, "input_scale", float(before * k)?);
        if let Some(u) = t.get("u_max").and_then(Item::as_value) {
            let u = u
                .as_float()
                .or_else(|| u.as_integer().map(|i| i as f64))
                .ok_or("u_max is not a number")?;
            set(t, "u_max", float(u * k)?);
        }
    }
    Ok(doc.to_string())
}

#[cfg(test)]
mod tests {
    use super::rescale_input;

    /// n = 2, m = 1: θ = [−a1, −a0, b1, b0, c1]; the b entries (indices 2, 3)
    /// ÷ 100, u_max × 100, everything else (values, comments, tables the
    /// rescale does not know) as written.
    #[test]
    fn the_b_entries_and_u_max_follow_the_input_unit() {
        let src = "# my plant\n[adaptation]\ntheta_min = [-3.0, 0, 10.0, 200, -1.0] # keep\ntheta_init = [-2.0, 0.0, 20.0, 400.0, 0.0]\ntheta_max = [-1.0, 0.0, 30.0, 600.0, 1.0]\nrate_max = [1.0, 0.0, 50.0, 70.0, 2.0]\n[controller]\nu_max = 24\n[simulation]\ntheta_true = [-2.5, 0.0, 30.0, 500.0, 0.5]\n[estimator]\np0 = 1.0\np_max = 1.0\nrate = [2.0, 0.0, 20.0, 400.0, 2.0]\npull = [5.0, 0.0, 5.0, 5.0, 5.0]\n[other]\nx = 1\n";
        let out = rescale_input(src, 2, 1, 100.0).unwrap();
        let doc: toml_edit::DocumentMut = out.parse().unwrap();
        let list = |t: &str, k: &str| -> Vec<f64> {
            doc[t][k]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_float().unwrap())
                .collect()
        };
        assert_eq!(list("adaptation", "theta_min"), [-3.0, 0.0, 0.1, 2.0, -1.0]);
        assert_eq!(list("adaptation", "theta_init"), [-2.0, 0.0, 0.2, 4.0, 0.0]);
        assert_eq!(list("adaptation", "theta_max"), [-1.0, 0.0, 0.3, 6.0, 1.0]);
        assert_eq!(list("adaptation", "rate_max"), [1.0, 0.0, 0.5, 0.7, 2.0]);
        assert_eq!(list("simulation", "theta_true"), [-2.5, 0.0, 0.3, 5.0, 0.5]);
        assert_eq!(list("estimator", "rate"), [2.0, 0.0, 0.2, 4.0, 2.0]);
        assert_eq!(list("estimator", "pull"), [5.0, 0.0, 5.0, 5.0, 5.0]);
        assert_eq!(doc["estimator"]["p0"].as_float(), Some(1.0));
        assert_eq!(doc["controller"]["u_max"].as_float(), Some(2400.0));
        assert_eq!(doc["controller"]["input_scale"].as_float(), Some(100.0));
        let twice = rescale_input(&out, 2, 1, 10.0).unwrap();
        let doc2: toml_edit::DocumentMut = twice.parse().unwrap();
        assert_eq!(doc2["controller"]["input_scale"].as_float(), Some(1000.0));
        assert_eq!(doc["other"]["x"].as_integer(), Some(1));
        assert!(out.starts_with("# my plant\n"), "{out}");
        assert!(out.contains("# keep"), "{out}");
    }
}
