# MinIO built from source at deploy/local/setup.sh's pinned version (MinIO ships its community edition as
# source, so the cluster runs the very server the local stack and the tests run). Build from the repository root:
#   deploy/containers/build.sh minio
ARG GO_IMAGE=docker.io/library/golang:1.26-bookworm
ARG RUNTIME_IMAGE=docker.io/library/debian:bookworm-slim

FROM ${GO_IMAGE} AS build
ARG MINIO_VERSION=v0.0.0-20260212201848-7aac2a2c5b7c
RUN CGO_ENABLED=0 GOBIN=/out GOFLAGS=-buildvcs=false go install github.com/minio/minio@${MINIO_VERSION}

FROM ${RUNTIME_IMAGE}
RUN apt-get update \
 && apt-get install -y --no-install-recommends ca-certificates \
 && rm -rf /var/lib/apt/lists/*
COPY --from=build /out/minio /usr/local/bin/minio
ENV MINIO_BROWSER=off MINIO_UPDATE=off HOME=/tmp
USER 10001:10001
EXPOSE 9000
ENTRYPOINT ["/usr/local/bin/minio"]
CMD ["server", "/data", "--address", ":9000"]
