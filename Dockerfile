# swivel: build with the Rust image, run on Debian slim as a non-root user.
#   docker build -t swivel .
#   docker run --rm -p 8080:8080 swivel
FROM rust:1.95-bookworm AS build
WORKDIR /src
# The manifest names the bench targets, so their files come along; tests and dev-dependencies
# are not built (cmake is needed only for the ik-geo benchmark peer).
COPY Cargo.toml Cargo.lock ./
COPY src src
COPY web web
COPY benches benches
RUN cargo build --release --locked --bin swivel

FROM debian:bookworm-slim
RUN apt-get update \
    && apt-get install -y --no-install-recommends curl \
    && rm -rf /var/lib/apt/lists/* \
    && useradd --system --uid 10001 --no-create-home --shell /usr/sbin/nologin swivel
COPY --from=build /src/target/release/swivel /usr/local/bin/swivel
USER 10001
ENV SWIVEL_ADDR=0.0.0.0:8080
EXPOSE 8080
HEALTHCHECK --interval=10s --timeout=3s --start-period=5s --retries=3 \
    CMD curl -fsS http://127.0.0.1:8080/healthz || exit 1
# SIGTERM stops accepting, lets requests finish and closes WebSockets with 1001.
STOPSIGNAL SIGTERM
ENTRYPOINT ["swivel"]
CMD ["serve"]
