//! Run path `$ORIGIN` (as DT_RPATH, which also serves libode's own dependency on libccd), so
//! the FMU finds the ODE libraries shipped beside it.
fn main() {
    println!("cargo:rustc-cdylib-link-arg=-Wl,--disable-new-dtags,-rpath,$ORIGIN");
}
