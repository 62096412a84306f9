//! Print an FMU's summary (like `fmpy info`); FILE is an .fmu or a modelDescription.xml.

use levelsim::Error;
use std::path::PathBuf;

/// `levelsim info`'s arguments.
#[derive(clap::Args)]
pub struct Args {
    /// The .fmu file, or a modelDescription.xml.
    pub file: PathBuf,
    /// Also load the binary, instantiate and free one instance (.fmu only).
    #[arg(long)]
    pub load: bool,
    /// Write the description as levelsim reads and writes it to this file (a check of the
    /// reader and writer against other tools).
    #[arg(long, hide = true)]
    pub rewrite_xml: Option<PathBuf>,
}

/// Run the command.
pub fn exec(args: Args) -> Result<(), Error> {
    let Args {
        file,
        load,
        rewrite_xml,
    } = args;
    let is_xml = file
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("xml"));
    if load && is_xml {
        return Err(Error::Invalid(format!(
            "{}: --load needs an .fmu (a modelDescription.xml has no binary)",
            file.display()
        )));
    }
    if let Some(text) = levelsim::info::fmi3_text(&file, is_xml)? {
        let xml = is_xml.then_some(text.as_str());
        super::print_out(&levelsim::info::fmi3_info(&file, xml, load)?);
        return Ok(());
    }
    let md = if is_xml {
        modeldescription::ModelDescription::from_file(&file)
            .map_err(|e| Error::Invalid(e.to_string()))?
    } else {
        fmi2_import::Fmu::read_description(&file)?
    };
    if let Some(out) = rewrite_xml {
        let xml = md.to_xml().map_err(|e| Error::Invalid(e.to_string()))?;
        std::fs::write(&out, xml).map_err(|e| Error::io(&out, e))?;
    }
    super::print_out(&levelsim::info::summary(&md));
    if load {
        let fmu = fmi2_import::Fmu::open(&file)?;
        let inst = fmu.instantiate("levelsim-info", false, false)?;
        drop(inst);
        println!(
            "\nLoaded {}, instantiated and freed one instance: OK",
            fmu.identifier
        );
    }
    Ok(())
}
