# Sourced by the tests of the grancyl program: tiny_scene NAME N prints a scene of N grains in
# a 10 x 8 drum for 0.02 revolutions (a second or so), [fill] last so lines can be appended.
tiny_scene() {
  cat <<EOT
name = "$1"
revolutions = 0.02
threads = 1
[drum]
diameter = 10.0
length = 8.0
omega = 0.5
[fill]
n = $2
EOT
}
