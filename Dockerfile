# swivel: build with the Rust image, run on Debian slim as a non-root user.
#   docker build -t swivel:0.1.0 .
#   docker run --rm -p 8080:8080 swivel:0.1.0
FROM rust:1.95-bookworm AS build
WORKDIR /src
# The manifest names the bench targets, so their files come along; tests and dev-dependencies
# are not built (cmake is needed only for the ik-geo benchmark peer).
COPY Cargo.toml Cargo.lock ./
COPY src src
COPY web web
COPY benches benches
RUN cargo build --release --locked --bin swivel

# No package is installed: the binary needs only libc. There is no HEALTHCHECK (it would need
# an HTTP client in the image, and Kubernetes ignores it): the Deployment's probes ask
# /healthz and /readyz.
FROM debian:bookworm-slim
RUN groupadd --system --gid 10001 swivel \
    && useradd --system --uid 10001 --gid 10001 --no-create-home --shell /usr/sbin/nologin swivel
COPY --from=build /src/target/release/swivel /usr/local/bin/swivel
USER 10001:10001
ENV SWIVEL_ADDR=0.0.0.0:8080
EXPOSE 8080 9090
# SIGTERM: /readyz answers 503 for the drain, then the server stops accepting, lets requests
# and streamed plans finish within the grace, and exits 0.
STOPSIGNAL SIGTERM
ENTRYPOINT ["swivel"]
CMD ["serve"]
