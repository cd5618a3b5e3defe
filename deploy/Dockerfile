# trackplan gRPC service image. Build from the repository root:
#   docker build -f deploy/Dockerfile -t trackplan .
# Run (maps from the image, or mount your own over /srv/trackplan/maps):
#   docker run --rm -p 50051:50051 -p 9090:9090 trackplan

FROM rust:1-bookworm AS build
WORKDIR /src
COPY . .
RUN cargo build --release --locked --bin trackplan

FROM debian:bookworm-slim
COPY --from=build /src/target/release/trackplan /usr/local/bin/trackplan
COPY --chown=65532:65532 maps /srv/trackplan/maps
COPY --chown=65532:65532 vehicles /srv/trackplan/vehicles
WORKDIR /srv/trackplan
# An unprivileged user; it writes only what Maps.Put and Vehicles.Put store into the served
# directories.
USER 65532:65532
EXPOSE 50051 9090
# Listen on every interface inside the container; the orchestrator decides who can reach it.
ENTRYPOINT ["trackplan", "serve", "--listen", "0.0.0.0:50051", "--metrics-addr", "0.0.0.0:9090", "--log-format", "json"]
