//! Compiles `proto/trackplan/v1/*.proto` into Rust (prost messages, tonic services) when the
//! `service` feature is on. protox parses the files in Rust, so no system `protoc` is needed;
//! the descriptor set is also written out for gRPC reflection.

fn main() {
    println!("cargo:rerun-if-changed=proto");
    #[cfg(feature = "service")]
    if let Err(e) = service::generate() {
        eprintln!("proto generation failed: {e}");
        std::process::exit(1);
    }
}

#[cfg(feature = "service")]
mod service {
    use std::path::PathBuf;

    const PROTOS: [&str; 5] = [
        "proto/trackplan/v1/types.proto",
        "proto/trackplan/v1/planner.proto",
        "proto/trackplan/v1/turning_model.proto",
        "proto/trackplan/v1/maps.proto",
        "proto/trackplan/v1/vehicles.proto",
    ];

    pub fn generate() -> Result<(), Box<dyn std::error::Error>> {
        let out = PathBuf::from(std::env::var("OUT_DIR")?);
        let fds = protox::compile(PROTOS, ["proto"])?;
        let bytes = protox::prost::Message::encode_to_vec(&fds);
        std::fs::write(out.join("trackplan_descriptor.bin"), bytes)?;
        tonic_prost_build::configure()
            .build_client(true)
            .build_server(true)
            .compile_fds(fds)?;
        Ok(())
    }
}
