//! `documentation/index.html` inside the FMU archive, written from the same variable
//! table as the model descriptions (`variables::table`): what the model is, how its
//! inputs are timed, its sign conventions and every variable with unit, range, nominal
//! and start.
use crate::variables::{escape, fmi2_scalars, roles, type_name, Fmi, Start, Var};
use fretting::scene::Scene;
use std::fmt::Write as _;

/// The page for the FMU of `scene` in FMI version `fmi`.
pub fn index(scene: &Scene, vars: &[Var], fmi: Fmi) -> String {
    let mut x = String::new();
    let version = if fmi == Fmi::V2 { "2.0" } else { "3.0" };
    let title = escape(&scene.file.title);
    writeln!(x, "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>fretting FMU: {title}</title>\n<style>body{{font-family:sans-serif;max-width:70em;margin:1em auto}} table{{border-collapse:collapse}} td,th{{border:1px solid #bbb;padding:2px 6px;vertical-align:top}} th{{background:#eee}}</style></head><body>").unwrap();
    writeln!(x, "<h1>fretting (FMI {version} co-simulation): {title}</h1>").unwrap();
    writeln!(x, "<p>{}</p>", escape(&scene.file.description)).unwrap();
    x.push_str(&model_section(scene));
    x.push_str(&timing_section(fmi));
    x.push_str(SIGNS);
    x.push_str(&variable_table(vars, fmi));
    x.push_str("</body></html>\n");
    x
}

/// What is modelled: the contact laws, the bulk, the modelled part.
fn model_section(scene: &Scene) -> String {
    let fraction = scene.model.modelled_fraction();
    let part = if fraction < 1.0 {
        format!("a part of the body (1/{} of it, cut by symmetry planes): the resultants are the modelled part's; the <code>full_body.*</code> outputs scale them up", (1.0 / fraction).round())
    } else {
        "the whole body".to_string()
    };
    format!(
        "<h2>The model</h2>\n<p>Quasi-static contact of an elastic body with a rigid foundation: Signorini contact, Coulomb friction \
         (<code>mu</code>) and Archard wear (<code>wear_coefficient</code> k, 1/Pa) at {} contact nodes, solved by the \
         augmented-Lagrangian Newton method of Str&ouml;mberg (1999) with backward Euler in time. The model is {part}. \
         Units are SI throughout (m, N, Pa, s). The wear law's time is the simulation time: Archard's law accumulates over the \
         slip of each increment, so the wear depends on the load path, not on the communication step size beyond the \
         time-step error of the increments.</p>\n",
        scene.model.surface.len()
    )
}

/// How inputs between communication points are taken.
fn timing_section(fmi: Fmi) -> String {
    let between = match fmi {
        Fmi::V2 => "With input derivatives (<code>fmi2SetRealInputDerivatives</code>, order 1) the inputs ramp along them over the step, \
                    so the step ends at the value the master means for its end",
        Fmi::V3 => "With the intermediate update (<code>intermediateUpdate</code>, asked at each solver increment) the master gives \
                    the inputs at each increment's time; after each increment it may read the outputs it listed in \
                    <code>requiredIntermediateVariables</code> (the <code>*_step</code> ones over the step so far), and, instantiated with <code>earlyReturnAllowed</code>, end the \
                    step at the first increment's end at or after its <code>earlyReturnTime</code>",
    };
    format!(
        "<h2>Input timing</h2>\n<p>A communication step of length h takes <code>increments_per_step</code> solver increments, \
         each in as many backward-Euler sub-increments as <code>accuracy</code> needs (one at accuracy 0), \
         and reaches, at its end, the input values set before it; the inputs ramp linearly from their values at the last \
         step's end. {between}. A master that sets the input sampled at the step's start and gives neither (plain \
         <code>simulate_fmu</code> with an input table) is one step behind the table: shift the table by one step, or give \
         the derivatives. The outputs are those of the state after the last step (no direct feedthrough). \
         Directional derivatives are those of the last step's map (its outputs at its end against the inputs it reached, \
         its start state held: the contact's tangent stiffness over the step), computed by re-solving the step.</p>\n"
    )
}

const SIGNS: &str = "<h2>Sign conventions</h2>\n<ul>\
<li><code>indentation</code> (d_n) is the foundation's displacement towards the body; <code>tangential_t</code>, \
<code>tangential_o</code> move it along the surface's t axis and o = n &times; t.</li>\
<li><code>normal_force</code> is the sum of P_n, the force the body exerts on the foundation (&gt; 0 in compression); \
<code>tangential_force_t</code>, <code>tangential_force_o</code> are the sums of P_t, P_o, the friction the body exerts on \
the foundation along t and o.</li>\
<li>Under force control (<code>control_*</code> = 1) the foundation's position along that direction is solved and is an \
output (<code>foundation_d_*</code>); <code>prescribed_normal_force</code> pushes the foundation towards the body, the \
prescribed tangential forces pull it along t and o, so the contact's tangential resultant is their negative.</li>\
<li><code>pressure</code> is P_n / I_i per node; <code>node_weight</code> is I_i (m&sup2;), so the sum of pressure times \
node_weight is <code>normal_force</code>; <code>status</code> is 0 open, 1 stick, 2 slip.</li></ul>\n";

/// Every variable: name, causality, type, unit, range (and nominal), start.
fn variable_table(vars: &[Var], fmi: Fmi) -> String {
    let mut x = String::from("<h2>Variables</h2>\n<table>\n<tr><th>name</th><th>causality</th><th>type</th><th>unit</th><th>range</th><th>start</th><th>description</th></tr>\n");
    // FMI 2.0 lists what `fmi2_scalars` keeps (no node positions, no arrays above
    // `MAX_NODE_OUTPUTS`).
    let listed: Vec<usize> = match fmi {
        Fmi::V2 => fmi2_scalars(vars).into_iter().map(|(i, _)| i).collect(),
        Fmi::V3 => (0..vars.len()).collect(),
    };
    for (i, v) in vars.iter().enumerate() {
        if !listed.contains(&i) {
            continue;
        }
        let kind = type_name(v, fmi);
        let items = v.enumeration.map_or(String::new(), |e| {
            let items: Vec<String> =
                e.items.iter().map(|(name, value, _)| format!("{value} {name}")).collect();
            format!(" <code>{}</code>: {}", e.name, items.join(", "))
        });
        let shape = match (v.dims.as_slice(), fmi) {
            ([], _) => String::new(),
            (d, Fmi::V3) => d.iter().map(|n| format!("[{n}]")).collect(),
            ([n, ..], Fmi::V2) => {
                format!(" (scalars <code>{}[1]</code> to <code>[{n}]</code>)", escape(&v.name))
            }
        };
        let causality = roles(v).0;
        let bound = |b: Option<f64>, sign: &str| b.map(|b| format!("{sign} {b}"));
        let nominal = v.nominal.map(|n| format!("nominal {n:e}"));
        let range = [bound(v.range.0, "&ge;"), bound(v.range.1, "&le;"), nominal]
            .into_iter()
            .flatten()
            .collect::<Vec<_>>()
            .join(", ");
        let start = match &v.start {
            Some(Start::Real(r)) => format!("{r:e}"),
            Some(Start::Integer(i)) => i.to_string(),
            Some(Start::String(s)) => escape(s),
            Some(Start::Reals(r)) => format!("{} values", r.len()),
            None => String::new(),
        };
        writeln!(
            x,
            "<tr><td><code>{}</code></td><td>{causality}</td><td>{kind}{shape}{items}</td><td>{}</td><td>{range}</td><td>{start}</td><td>{}</td></tr>",
            escape(&v.name),
            v.unit.unwrap_or(""),
            escape(&v.description)
        )
        .unwrap();
    }
    x.push_str("</table>\n");
    x
}
