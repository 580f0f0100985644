# The MDMP Studio image for clusters (docs/cluster.md): Debian 12, the packages of
# scripts/install-deps.sh (the same list the README's commands install, so the two cannot drift),
# mdmp built in Release (portable: no -march=native, the nodes may differ from the build machine)
# and installed to /usr/local.
#   docker build -t mdmp-studio .
#   docker run --rm -v "$PWD:/work" -w /work mdmp-studio render docs/examples/paper-comparison.json --out-dir out
FROM debian:12
ENV DEBIAN_FRONTEND=noninteractive
COPY scripts/install-deps.sh /tmp/install-deps.sh
RUN bash /tmp/install-deps.sh && rm -rf /var/lib/apt/lists/*
COPY . /src
RUN cmake -S /src -B /build -G Ninja -DCMAKE_BUILD_TYPE=Release -DMDMP_BUILD_TESTS=OFF -DMDMP_BUILD_BENCH=OFF -DMDMP_NATIVE=OFF \
 && cmake --build /build --target mdmp \
 && cmake --install /build --prefix /usr/local \
 && rm -rf /build
# Headless: EGL on Mesa (llvmpipe on CPUs; a GPU's driver when the node has one and it is mounted).
ENV MDMP_CACHE=/cache
ENTRYPOINT ["mdmp"]
