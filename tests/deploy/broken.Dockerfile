# Deliberately bad Dockerfile: scripts/check-deploy.sh requires dockerfilelint to reject it
# (apt-get update in its own layer, an out-of-range port, a malformed HEALTHCHECK option).
FROM debian:bookworm-slim
RUN apt-get update
RUN apt-get install -y libgrpc++1.51
EXPOSE 99999
HEALTHCHECK --interval 10s CMD calibctl health
ENTRYPOINT ["/usr/local/bin/calibd"]
