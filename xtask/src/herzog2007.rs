//! (being written: placeholder so the workspace compiles)
/// Placeholder.
pub fn eval(_ctx: &crate::registry::EvalContext) -> anyhow::Result<crate::report::Report> {
    anyhow::bail!("herzog2007 evaluation is being written")
}
