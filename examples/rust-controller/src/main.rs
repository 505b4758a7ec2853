//! `piezogait-example-bang-bang`: the bang-bang law of this crate as a piezogait controller
//! process. The whole program is one call: [`controller_proc::external::serve`] joins the
//! run the launcher started it for and builds one law per external joint from the joint's
//! `[controller.external.params]`.

use std::process::ExitCode;

use controller_proc::external::{self, JointContext};
use piezogait_example_bang_bang::{BangBang, BangBangParams};

fn main() -> ExitCode {
    external::serve("piezogait-example-bang-bang", |ctx: &JointContext| {
        let p = BangBangParams::from_json(ctx.params)?;
        Ok(Box::new(BangBang::new(p)))
    })
}
