# calibd configuration for the factory overlay (replaces base/calibd.yaml).
port: 50051
bind: 0.0.0.0
# Calibration jobs run in parallel up to this many; match resources.limits.cpu.
workers: 4
max_scan_points: 4000000
# Must stay below terminationGracePeriodSeconds (patch: 90 s).
drain_seconds: 60
log_level: info
