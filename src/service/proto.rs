//! The generated `trackplan.v1` messages, clients and servers (from `proto/trackplan/v1`).

#![allow(missing_docs, clippy::all, clippy::pedantic)]

tonic::include_proto!("trackplan.v1");

/// The encoded descriptor set of every `trackplan.v1` file, for gRPC reflection.
pub const FILE_DESCRIPTOR_SET: &[u8] =
    include_bytes!(concat!(env!("OUT_DIR"), "/trackplan_descriptor.bin"));
