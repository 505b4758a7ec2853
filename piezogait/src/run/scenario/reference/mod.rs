//! The scenario reference: a scenario printed with every key commented (unit, default,
//! allowed range, meaning, equation), keys it leaves at their default printed commented-out
//! with the default (`piezogait scenarios --show NAME`), and the same for every key of every
//! table (`piezogait scenarios --reference`, the README's "Scenario reference"). The rows come
//! from the tables the validators check with ([`models::keys`]), so the printout cannot drift
//! from what `validate` accepts.

#[cfg(test)]
mod array_tests;
pub mod tables;
#[cfg(test)]
mod tests;

use controllers::kind::KindTable;
use models::keys::{KeyDef, KeyDefault};
use toml::{Table, Value};

/// One table of the reference: its key in the parent, its rows, and the sub-tables the
/// reference describes (others a scenario sets are printed as set).
struct Node {
    name: &'static str,
    rows: &'static [KeyDef],
    children: Vec<Node>,
    /// Said after the header: what the table is for.
    note: &'static str,
    shape: Shape,
}

/// How a described table appears in a scenario.
#[derive(Clone, Copy)]
enum Shape {
    /// `[path]`, once.
    Table,
    /// `[[path]]`, any number of entries with the same keys.
    Array,
    /// `[[path]]`, each entry's keys the node's rows (`kind`, …) and those of its `kind`:
    /// (kind, rows, what it does).
    ByKind(&'static [(&'static str, &'static [KeyDef], &'static str)]),
}

const fn leaf(name: &'static str, rows: &'static [KeyDef], note: &'static str) -> Node {
    Node {
        name,
        rows,
        children: Vec::new(),
        note,
        shape: Shape::Table,
    }
}

fn run_node() -> Node {
    Node {
        name: "run",
        rows: tables::RUN,
        children: vec![leaf("cpu_affinity", tables::CPU_AFFINITY, "CPUs per role")],
        note: "how the processes run (never what they compute, except seed)",
        shape: Shape::Table,
    }
}

/// `[plant]`, with the robot's tables when `robot` (a robot scenario, or the reference).
fn plant_node(robot: bool) -> Node {
    use plant_proc::config::keys as p;
    let mut children = vec![
        leaf("custom", p::CUSTOM, "preset = \"custom\""),
        leaf(
            "parametric",
            p::PARAMETRIC,
            "uncertainty = \"parametric-corners\"",
        ),
        leaf("deviations", p::DEVIATIONS, "uncertainty = \"explicit\""),
        leaf(
            "sensor_circuit",
            p::SENSOR_CIRCUIT,
            "noise_model = \"circuit\"",
        ),
    ];
    if robot {
        children.extend(robot_nodes());
    }
    Node {
        name: "plant",
        rows: p::PLANT,
        children,
        note: "the physics of a run",
        shape: Shape::Table,
    }
}

/// `[plant.robot]` with its terrain, and `[[plant.disturbances]]`.
fn robot_nodes() -> [Node; 2] {
    use plant_proc::config::keys as p;
    let array = |name, rows, note| Node {
        shape: Shape::Array,
        ..leaf(name, rows, note)
    };
    let terrain = Node {
        children: vec![
            array(
                "patches",
                p::PATCH,
                "a friction patch; at most 64, where they overlap the later one wins",
            ),
            array(
                "steps",
                p::STEP,
                "a step obstacle (its top and sides have the ground's friction); at most 64",
            ),
        ],
        ..leaf(
            "terrain",
            p::TERRAIN,
            "the ground; patches and steps in its frame (x forward, z sideways, y up)",
        )
    };
    [
        Node {
            children: vec![terrain],
            ..leaf(
                "robot",
                p::ROBOT,
                "model = \"robot\": geometry, masses, contact and solver (SI units)",
            )
        },
        Node {
            shape: Shape::ByKind(&p::DISTURBANCE_KINDS),
            ..leaf(
                "disturbances",
                p::DISTURBANCE,
                "robot: a change while it runs, logged and hashed; one entry each, in time order",
            )
        },
    ]
}

/// A kind's table (and its sub-tables) as the reference describes it.
fn kind_node(t: &'static KindTable) -> Node {
    Node {
        children: t.children.iter().map(|c| kind_node(c)).collect(),
        ..leaf(t.name, t.rows, t.note)
    }
}

/// The `[controller.<kind>]` tables kind `kind` reads (every kind's for `None` or a kind
/// not registered), from the kinds' registry.
fn controller_node(name: &'static str, kind: Option<&str>) -> Node {
    let tables = match kind.and_then(controllers::config::registered) {
        Some(r) => r.def.tables.to_vec(),
        None => controllers::config::every_table(),
    };
    Node {
        name,
        rows: controllers::config::CONTROLLER,
        children: tables.into_iter().map(kind_node).collect(),
        note: if name == "controller" {
            "the joints' controller; only the selected kind's table is read"
        } else {
            "robot: joint 0 = lift, 1 = swing; the same keys as [controller]"
        },
        shape: Shape::Table,
    }
}

fn monitor_node() -> Node {
    Node {
        name: "monitor",
        rows: monitor::config::MONITOR,
        children: vec![leaf(
            "analog",
            monitor::config::ANALOG,
            "the analog drive (2.4)",
        )],
        note: "power models (Chapter 2); all SI",
        shape: Shape::Table,
    }
}

/// The scenario `table` with every key commented: what `scenarios --show` prints. Parsed
/// back, it is `table` again (commented lines are defaults or descriptions only).
pub fn annotated(table: &Table) -> String {
    let mut out = String::new();
    emit_rows(&mut out, tables::TOP, Some(table), &["joint_controller"]);
    let get = |k: &str| table.get(k).and_then(Value::as_table);
    let model = get("plant").and_then(|p| p.get("model")?.as_str());
    for node in [run_node(), plant_node(model == Some("robot"))] {
        out.push('\n');
        emit(&mut out, node.name, &node, get(node.name));
    }
    let kind = |t: Option<&Table>| t.and_then(|t| t.get("kind")?.as_str().map(str::to_owned));
    out.push('\n');
    let c = controller_node("controller", kind(get("controller")).as_deref());
    emit(&mut out, "controller", &c, get("controller"));
    let joints = table.get("joint_controller").and_then(Value::as_array);
    for j in joints.into_iter().flatten().filter_map(Value::as_table) {
        out.push('\n');
        let n = controller_node("joint_controller", kind(Some(j)).as_deref());
        emit_as(
            &mut out,
            "joint_controller",
            "[[joint_controller]]",
            &n,
            Some(j),
        );
    }
    out.push('\n');
    emit(&mut out, "monitor", &monitor_node(), get("monitor"));
    out
}

/// Every key of every table, commented out with its default: the README's reference.
pub fn reference() -> String {
    let mut out = String::new();
    emit_rows(&mut out, tables::TOP, None, &[]);
    for node in [
        run_node(),
        plant_node(true),
        controller_node("controller", None),
    ] {
        out.push('\n');
        emit(&mut out, node.name, &node, None);
    }
    out.push('\n');
    out.push_str(&line(
        "# [[joint_controller]]",
        "robot: one per joint (0 = lift, 1 = swing), the same keys as [controller]",
    ));
    out.push('\n');
    emit(&mut out, "monitor", &monitor_node(), None);
    out
}

/// The row of the key at `path` (`plant.iterations`, `controller.saa.r`,
/// `joint_controller[1].saa.r`, `plant.robot.terrain.kind`), if the reference describes it;
/// keys of `[[plant.disturbances]]` depend on their entry's kind and are not looked up.
pub fn def_at(path: &str) -> Option<&'static KeyDef> {
    let mut parts = path.split('.').map(|p| p.split('[').next().unwrap_or(p));
    let top = parts.next()?;
    let rest: Vec<&str> = parts.collect();
    let Some((key, tables)) = rest.split_last() else {
        return tables::TOP.iter().find(|d| d.key == top);
    };
    let mut node = match top {
        "run" => run_node(),
        "plant" => plant_node(true),
        "controller" | "joint_controller" => controller_node("controller", None),
        "monitor" => monitor_node(),
        _ => return None,
    };
    for t in tables {
        let i = node.children.iter().position(|c| c.name == *t)?;
        node = node.children.swap_remove(i);
    }
    node.rows.iter().find(|d| d.key == *key)
}

fn emit(out: &mut String, path: &str, node: &Node, t: Option<&Table>) {
    emit_as(out, path, &format!("[{path}]"), node, t);
}

fn emit_as(out: &mut String, path: &str, header: &str, node: &Node, t: Option<&Table>) {
    emit_table(out, path, header, node.note, node.rows, &node.children, t);
}

/// The table at `path` under `header`: its rows, then what it sets beyond them, then its
/// sub-tables (described ones, commented out when absent, and any others as set).
fn emit_table(
    out: &mut String,
    path: &str,
    header: &str,
    note: &str,
    rows: &[KeyDef],
    children: &[Node],
    t: Option<&Table>,
) {
    let c = if t.is_some() { "" } else { "# " };
    out.push_str(&line(&format!("{c}{header}"), note));
    let described: Vec<&str> = children.iter().map(|n| n.name).collect();
    emit_rows(out, rows, t, &described);
    for child in children {
        let sub = t.and_then(|t| t.get(child.name));
        let path = format!("{path}.{}", child.name);
        match child.shape {
            Shape::Table => emit(out, &path, child, sub.and_then(Value::as_table)),
            Shape::Array | Shape::ByKind(_) => {
                emit_array(out, &path, child, sub.and_then(Value::as_array));
            }
        }
    }
    for (k, v) in t.into_iter().flatten() {
        let known = described.contains(&k.as_str()) || rows.iter().any(|r| r.key == k);
        if let (Some(sub), false) = (v.as_table(), known) {
            let n = leaf(
                "",
                &[],
                "as set (validated by its own model, see the README)",
            );
            emit(out, &format!("{path}.{k}"), &n, Some(sub));
        }
    }
}

/// An array of tables at `path`: each entry a scenario sets, by its kind's rows for
/// [`Shape::ByKind`]; without entries, one commented-out entry (one per kind).
fn emit_array(out: &mut String, path: &str, node: &Node, entries: Option<&Vec<Value>>) {
    let header = format!("[[{path}]]");
    let Shape::ByKind(kinds) = node.shape else {
        match entries {
            Some(list) => list
                .iter()
                .filter_map(Value::as_table)
                .for_each(|e| emit_as(out, path, &header, node, Some(e))),
            None => emit_as(out, path, &header, node, None),
        }
        return;
    };
    let of_kind = |kind: &str| {
        let (rows, note) = kinds
            .iter()
            .find(|(k, _, _)| *k == kind)
            .map_or((&[][..], ""), |&(_, rows, note)| (rows, note));
        let all: Vec<KeyDef> = node.rows.iter().chain(rows).copied().collect();
        (all, note)
    };
    let Some(list) = entries else {
        // An example entry per kind: the kind set, so its keys are shown; all commented out.
        for (kind, _, _) in kinds {
            let (rows, note) = of_kind(kind);
            let example: Table = [("kind".to_owned(), Value::from(*kind))]
                .into_iter()
                .collect();
            let mut entry = String::new();
            emit_table(&mut entry, path, &header, note, &rows, &[], Some(&example));
            for l in entry.lines() {
                match l.strip_prefix("# ") {
                    Some(commented) => out.push_str(&format!("# {commented}\n")),
                    // Two of the padding's spaces make room for the "# ".
                    None => out.push_str(&format!("# {}\n", l.replacen("   # ", " # ", 1))),
                }
            }
        }
        return;
    };
    for e in list.iter().filter_map(Value::as_table) {
        let (rows, note) = of_kind(e.get("kind").and_then(Value::as_str).unwrap_or(""));
        emit_table(out, path, &header, note, &rows, &[], Some(e));
    }
}

/// The rows of one table (set: `key = value`, else commented out with the default) and the
/// values it sets beyond them, except the sub-tables `skip` and any other table.
fn emit_rows(out: &mut String, rows: &[KeyDef], t: Option<&Table>, skip: &[&str]) {
    for r in rows {
        let text = match (t.and_then(|t| t.get(r.key)), r.default) {
            (Some(v), _) => format!("{} = {}", r.key, inline(v)),
            (None, KeyDefault::Value(d)) => format!("# {} = {d}", r.key),
            (None, KeyDefault::Omitted(_)) => format!("# {} = <unset>", r.key),
            (None, KeyDefault::Required) => format!("# {} = <required>", r.key),
        };
        out.push_str(&line(&text, &r.comment()));
    }
    for (k, v) in t.into_iter().flatten() {
        let known = rows.iter().any(|r| r.key == k) || skip.contains(&k.as_str());
        if !known && !v.is_table() {
            out.push_str(&format!("{k} = {}\n", inline(v)));
        }
    }
}

/// A value as TOML writes it inline (arrays of tables as arrays of inline tables).
fn inline(v: &Value) -> String {
    v.to_string()
}

/// `text`, padded, then `# comment`.
fn line(text: &str, comment: &str) -> String {
    if comment.is_empty() {
        return format!("{text}\n");
    }
    format!("{text:<32} # {comment}\n")
}
