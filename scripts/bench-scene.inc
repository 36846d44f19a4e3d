# bench-scene.inc — sourced by scripts/bench.sh and scripts/compare-builds.sh: the 1M-particle
# benchmark scene, printed as TOML.
scene() {  # scene COUNT DURATION: gravity + drag + ground plane, symplectic Euler, dt = 1 ms
  cat <<EOF
[scene]
name = "p$1"
duration = $2
fps = 10
seed = 1
[solver]
integrator = "symplectic-euler"
dt = 0.001
[[particles]]
count = $1
min = [-1.0, 0.5, -1.0]
max = [1.0, 2.0, 1.0]
velocity_jitter = 2.0
[[force]]
type = "gravity"
[[force]]
type = "drag"
k = 0.01
[[collider]]
type = "plane"
restitution = 0.5
friction = 0.2
EOF
}
