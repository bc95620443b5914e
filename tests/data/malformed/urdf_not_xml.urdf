This is a robot, trust me.
link1 -> joint1 -> link2
