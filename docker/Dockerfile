# Multi-stage build: compile touchless, then ship the binary and the web demo on a slim image.
#   docker build -f docker/Dockerfile -t touchless .
#   docker run --rm -p 6450:6450 touchless
FROM rust:1.85-bookworm AS build
WORKDIR /src
COPY . .
RUN cargo build --release --bin touchless

FROM debian:bookworm-slim
RUN useradd --system --home /srv touchless
COPY --from=build /src/target/release/touchless /usr/local/bin/touchless
COPY --from=build /src/web-demo /srv/web-demo
WORKDIR /srv
USER touchless
EXPOSE 6450 3333/udp
# Inside a container the server must listen beyond loopback: set a token in production
# (`--token ...`); the demo image runs insecure for a first look.
ENTRYPOINT ["touchless", "serve", "--http", "0.0.0.0:6450"]
CMD ["--insecure"]
