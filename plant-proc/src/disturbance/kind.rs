//! What describes one disturbance kind: its static description ([`KindDef`]: its keys and,
//! for each of its numbers, the wire slot, the `events.csv` column and the `piezogait inject`
//! argument it travels in) and its hooks on its own fields ([`Kind`]: to and from its numbers,
//! its rules beyond the rows' ranges, how it changes a body). Each kind implements both in its
//! own module under [`super::kinds`], whose registry lists them once; the scenario tables,
//! validation, both codecs, the hash words, the scenario reference and `inject`'s command line
//! all read from there.

use models::keys::KeyDef;

use crate::fields::FieldError;

/// The most numbers a kind has (a terrain patch: μ and a rectangle).
pub const MAX_NUMBERS: usize = 5;

/// A kind's numbers in the order of its [`KindDef::numbers`]; those past its count are 0.
pub type Numbers = [f64; MAX_NUMBERS];

/// `v` as [`Numbers`].
pub fn numbers<const N: usize>(v: [f64; N]) -> Numbers {
    let mut out = [0.0; MAX_NUMBERS];
    out[..N].copy_from_slice(&v);
    out
}

/// A field of the wire message [`ipc_types::Inject`]. A slot a kind does not use is sent at
/// its neutral value ([`Slot::NEUTRAL`]) and ignored on receipt.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Slot {
    Value,
    /// `impulse_n_s[i]`.
    Impulse(usize),
    /// The whole-number fields.
    Leg,
    Joint,
    Stiffness,
    Gain,
}

impl Slot {
    /// Every slot, in the message's order.
    pub const ALL: [Slot; 8] = [
        Slot::Value,
        Slot::Impulse(0),
        Slot::Impulse(1),
        Slot::Impulse(2),
        Slot::Leg,
        Slot::Joint,
        Slot::Stiffness,
        Slot::Gain,
    ];

    /// What an unused slot carries: 0, or 1 for the factors (unchanged).
    pub fn neutral(self) -> f64 {
        match self {
            Slot::Stiffness | Slot::Gain => 1.0,
            _ => 0.0,
        }
    }

    /// Whether it carries a whole number (a `u32` on the wire).
    pub fn whole(self) -> bool {
        matches!(self, Slot::Leg | Slot::Joint)
    }
}

/// A number column of `events.csv`, after `time_s,t_ns,kind` (see [`super::csv`]): one unit
/// per column. A column a kind does not have holds its neutral value.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Column {
    FrictionMu,
    PayloadKg,
    ImpulseX,
    ImpulseY,
    ImpulseZ,
    Leg,
    JointIndex,
    Stiffness,
    Gain,
    X0,
    Z0,
    X1,
    Z1,
}

impl Column {
    /// Every column, in the header's order.
    pub const ALL: [Column; 13] = [
        Column::FrictionMu,
        Column::PayloadKg,
        Column::ImpulseX,
        Column::ImpulseY,
        Column::ImpulseZ,
        Column::Leg,
        Column::JointIndex,
        Column::Stiffness,
        Column::Gain,
        Column::X0,
        Column::Z0,
        Column::X1,
        Column::Z1,
    ];

    /// As the header spells it.
    pub fn name(self) -> &'static str {
        match self {
            Column::FrictionMu => "friction_mu",
            Column::PayloadKg => "payload_kg",
            Column::ImpulseX => "impulse_x_n_s",
            Column::ImpulseY => "impulse_y_n_s",
            Column::ImpulseZ => "impulse_z_n_s",
            Column::Leg => "leg",
            Column::JointIndex => "joint_index",
            Column::Stiffness => "stiffness",
            Column::Gain => "gain",
            Column::X0 => "x0_m",
            Column::Z0 => "z0_m",
            Column::X1 => "x1_m",
            Column::Z1 => "z1_m",
        }
    }

    /// The name older layouts gave it (one `value` column for μ and kg; the impulse without
    /// its unit; `joint`), if another.
    pub fn older_name(self) -> Option<&'static str> {
        Some(match self {
            Column::FrictionMu | Column::PayloadKg => "value",
            Column::ImpulseX => "impulse_x",
            Column::ImpulseY => "impulse_y",
            Column::ImpulseZ => "impulse_z",
            Column::JointIndex => "joint",
            _ => return None,
        })
    }

    /// What it holds for a kind that does not have it: 0, or 1 for the factors.
    pub fn neutral(self) -> f64 {
        match self {
            Column::Stiffness | Column::Gain => 1.0,
            _ => 0.0,
        }
    }

    /// Whether it holds a whole number.
    pub fn whole(self) -> bool {
        matches!(self, Column::Leg | Column::JointIndex)
    }
}

/// A `piezogait inject <kind>` argument.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Arg {
    /// Its id (`x0`) and the name its usage shows (`X0`).
    pub id: &'static str,
    pub value_name: &'static str,
    /// Its `--help` line.
    pub help: &'static str,
}

/// One number of a kind: where it is checked, and where it travels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Number {
    /// Its row in the kind's table (an array row such as `rect_m` holds several numbers).
    pub key: &'static str,
    /// As errors name it after their prefix (`rect_m[2] (x1)`).
    pub field: &'static str,
    pub slot: Slot,
    pub column: Column,
    pub arg: Arg,
}

/// `piezogait inject <name> …`: the subcommand of a kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Cli {
    /// The subcommand (`patch` for `terrain-patch`).
    pub name: &'static str,
    /// Its `--help` line.
    pub about: &'static str,
    /// Its example's arguments (`0.3`) and what the example shows (may be empty).
    pub example: &'static str,
    pub example_note: &'static str,
    /// Indices into [`KindDef::numbers`], in the order the arguments are typed.
    pub order: &'static [usize],
}

/// The static description of a kind.
#[derive(Debug, Clone, Copy)]
pub struct KindDef {
    /// As scenarios and `events.csv` spell it (`terrain-patch`).
    pub name: &'static str,
    /// Its number on the wire ([`ipc_types::Inject::kind`]).
    pub wire: u32,
    /// What it does, said after its entry's header in the scenario reference.
    pub about: &'static str,
    /// Its own keys, beside `t_s` and `kind`: the validators check their ranges from them.
    pub rows: &'static [KeyDef],
    pub numbers: &'static [Number],
    pub cli: Cli,
}

/// What a disturbance can change on a body (the robot body implements it).
pub trait Target {
    /// Every ground contact's friction from now on, patches removed.
    fn set_friction(&mut self, mu: f64);
    /// A friction patch `mu` over the ground-frame rectangle [x0, z0, x1, z1] (m).
    fn add_friction_patch(&mut self, rect_m: [f64; 4], mu: f64);
    fn set_payload_kg(&mut self, kg: f64);
    /// An impulse on the body (N·s, y up).
    fn apply_push(&mut self, impulse_n_s: [f64; 3]);
    /// Scales joint `joint` of leg `leg`: its stiffness a1 and its gain b.
    fn set_joint_scales(&mut self, leg: usize, joint: usize, stiffness: f64, gain: f64);
}

/// The hooks of one kind on its own fields (the struct a scenario entry of that kind is read
/// into, `#[serde(deny_unknown_fields)]`).
pub trait Kind: Copy {
    const DEF: KindDef;
    /// Its numbers, in the order of [`KindDef::numbers`] (a whole number as its `f64`).
    fn numbers(&self) -> Numbers;
    /// The one of these numbers (as [`Kind::numbers`] gives them; whole numbers are whole).
    fn from_numbers(v: &Numbers) -> Self;
    /// Its rules beyond each number's range; errors name `<prefix><field>`.
    fn rules(&self, _prefix: &str) -> Result<(), FieldError> {
        Ok(())
    }
    /// Makes the change on `body`.
    fn apply(&self, body: &mut dyn Target);
}

/// An [`Arg`] (the usage shows `id` in capitals unless the kind names it otherwise).
pub const fn arg(id: &'static str, value_name: &'static str, help: &'static str) -> Arg {
    Arg {
        id,
        value_name,
        help,
    }
}

/// A [`Number`].
pub const fn number(
    key: &'static str,
    field: &'static str,
    slot: Slot,
    column: Column,
    arg: Arg,
) -> Number {
    Number {
        key,
        field,
        slot,
        column,
        arg,
    }
}
