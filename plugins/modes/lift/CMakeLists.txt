# The lift mode: the hand in the host's 4D simulation (sb.physics.v1).
sb_add_plugin(lift SOURCES lift.cpp)
