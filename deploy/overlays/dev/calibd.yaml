# calibd configuration for the dev overlay (replaces base/calibd.yaml).
port: 50051
bind: 0.0.0.0
workers: 1
max_scan_points: 2000000
# Must stay below terminationGracePeriodSeconds (base: 45 s).
drain_seconds: 10
log_level: debug
