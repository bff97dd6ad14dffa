//! Generates the LALRPOP parser from `grammar/gesture.lalrpop` into OUT_DIR.
fn main() {
    println!("cargo:rerun-if-changed=grammar/gesture.lalrpop");
    lalrpop::Configuration::new()
        .set_in_dir("grammar")
        .emit_rerun_directives(true)
        .process()
        .expect("the gesture grammar must build without conflicts");
}
