# The grasp server on Debian 12, in three stages: the models, the build, and a slim runtime that
# holds only the binary, its shared libraries, the models, WordNet and the web page.
#
#   docker build -f docker/Dockerfile -t grasp-server .
#   docker run -p 8080:8080 -v grasp-data:/var/lib/grasp-server grasp-server
#
# `make image` (docker/build_image.sh) builds and smoke-tests it with podman, making the base
# image locally where no registry is at hand. Behind a TLS-inspecting proxy, hand the host's CA
# bundle to the models stage as a build secret (it is never written into a layer):
#   --secret id=host-ca,src=/etc/ssl/certs/ca-certificates.crt
ARG BASE=debian:bookworm-slim

# The MediaPipe Hands networks from the npm registry, converted to ONNX. This stage reads only
# tools/ and models/, so no other edit fetches or converts them again.
FROM ${BASE} AS models
COPY tools/install_deps.sh tools/debian-packages-models.txt /src/tools/
RUN /src/tools/install_deps.sh /src/tools/debian-packages-models.txt \
 && rm -rf /var/lib/apt/lists/*
COPY tools/ /src/tools/
COPY models/ /src/models/
RUN --mount=type=secret,id=host-ca \
    if [ -s /run/secrets/host-ca ]; then export CURL_CA_BUNDLE=/run/secrets/host-ca; fi \
 && GRASP_CACHE_DIR=/tmp/grasp-cache /src/tools/prepare_default_model.sh /tmp/models \
 && install -d /opt/grasp-server/models \
 && cp -rL /tmp/models/default /opt/grasp-server/models/default \
 && rm -rf /tmp/models /tmp/grasp-cache

# The compiler and the -dev packages, then only the grasp-server target, from only the sources
# it is built from (README, tests, bench, docs and static do not reach this stage).
FROM ${BASE} AS build
COPY tools/install_deps.sh tools/debian-packages-build.txt /src/tools/
RUN /src/tools/install_deps.sh /src/tools/debian-packages-build.txt \
 && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY CMakeLists.txt ./
COPY server/ server/
COPY storage/ storage/
COPY api/ api/
RUN cmake -S . -B /build -DCMAKE_BUILD_TYPE=Release -DBUILD_TESTING=OFF \
      -DCMAKE_DISABLE_FIND_PACKAGE_benchmark=ON >/dev/null \
 && cmake --build /build -j"$(nproc)" --target grasp-server \
 && strip /build/grasp-server

# What runs: the runtime libraries (tools/debian-packages-runtime.txt), a system user without a
# home, the database on a volume. OpenCV's packages bring files no library links, which only a
# program using what the server never uses would open; dpkg leaves them out (the smoke test's ldd
# and its video recognition prove nothing needed went):
#   - libglx0's Mesa GPU drivers and the LLVM they compile shaders with (160 MB): no display;
#   - FFmpeg's Intel Quick Sync runtime and its plugins (25 MB), which libmfx loads only to
#     decode on an Intel GPU;
#   - GDAL's and PROJ's map projection data, DICOM dictionaries and gphoto2's camera drivers
#     (30 MB): imgcodecs' GDAL and DICOM readers and videoio's camera capture are never used;
#   - ISO code tables (3 MB), which GStreamer reads to name languages, and glibc's converters
#     for legacy character sets (8 MB), which only FFmpeg's subtitle and teletext decoders ask
#     for (UTF-8, UTF-16 and Latin-1 are built into glibc).
FROM ${BASE} AS runtime
COPY tools/install_deps.sh tools/debian-packages-runtime.txt /tmp/tools/
RUN printf 'path-exclude %s\n' '/usr/lib/*/dri/*' '/usr/lib/*/libLLVM-*.so*' '/usr/lib/*/libz3.so*' \
      '/usr/lib/*/libmfxhw64.so*' '/usr/lib/*/mfx/*' '/usr/share/proj/*' '/usr/share/gdal/*' \
      '/usr/share/gdcm-3.0/*' '/usr/lib/*/libgphoto2/*' \
      '/usr/share/iso-codes/*' '/usr/share/xml/iso-codes/*' '/usr/lib/*/gconv/*' \
      >/etc/dpkg/dpkg.cfg.d/grasp-server-unused-files \
 && /tmp/tools/install_deps.sh /tmp/tools/debian-packages-runtime.txt \
 && rm -rf /var/lib/apt/lists/* /tmp/tools \
 && useradd --system --user-group --no-create-home --home-dir /nonexistent \
      --shell /usr/sbin/nologin grasp \
 && install -d -o grasp -g grasp -m 0750 /var/lib/grasp-server
COPY --from=models /opt/grasp-server/models/ /opt/grasp-server/models/
COPY static/ /opt/grasp-server/static/
COPY --from=build /build/grasp-server /usr/local/bin/grasp-server

ARG VERSION=unknown
ARG REVISION=unknown
LABEL org.opencontainers.image.title="grasp-server" \
      org.opencontainers.image.description="Grasp-type recognition leveraging object affordance: an HTTP inference server" \
      org.opencontainers.image.version="${VERSION}" \
      org.opencontainers.image.revision="${REVISION}" \
      org.opencontainers.image.base.name="debian:bookworm-slim" \
      org.opencontainers.image.documentation="README.md, section Container image"

USER grasp
WORKDIR /var/lib/grasp-server
VOLUME /var/lib/grasp-server
EXPOSE 8080
ENV GRASP_HOST=0.0.0.0 \
    GRASP_PORT=8080 \
    GRASP_DB=/var/lib/grasp-server/affordances.db \
    GRASP_MODELS=/opt/grasp-server/models/default \
    GRASP_STATIC=/opt/grasp-server/static
# The binary asks its own /health on GRASP_PORT (no curl in the image).
HEALTHCHECK --interval=10s --timeout=5s --start-period=60s --retries=3 \
  CMD ["grasp-server", "health"]
STOPSIGNAL SIGTERM
CMD ["grasp-server"]
