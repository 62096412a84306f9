//! `levelsim export`: the .fmu files are readable by others (0644, like the SSP's) and their
//! model descriptions carry `generationDateAndTime` (from `SOURCE_DATE_EPOCH` when it is set).

use std::io::Read;
use std::os::unix::fs::PermissionsExt;

#[test]
fn exported_fmus_are_0644_with_a_generation_date() {
    let d = tempfile::tempdir().unwrap();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_levelsim"))
        .args(["export", "--out"])
        .arg(d.path())
        .env("SOURCE_DATE_EPOCH", "1797450005")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for name in ["PayloadLeveler", "TransportPlant", "TeamMotion"] {
        let p = d.path().join(format!("{name}.fmu"));
        let mode = std::fs::metadata(&p).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o644, "{name}.fmu mode {mode:o}");
        let mut z = zip::ZipArchive::new(std::fs::File::open(&p).unwrap()).unwrap();
        let mut xml = String::new();
        z.by_name("modelDescription.xml")
            .unwrap()
            .read_to_string(&mut xml)
            .unwrap();
        assert!(
            xml.contains(r#"generationDateAndTime="2026-12-16T19:40:05Z""#),
            "{name}: {}",
            &xml[..xml.len().min(600)]
        );
    }
}
