"""Formation control (thesis chapter 5): the outer loop of each vehicle in a formation.

Pure algorithm code. :mod:`.leader_frame` is the geometry of a follower about its
leader ((229)-(231) in one consistent convention), :mod:`.leader_follower` the PI
formation law (240), :mod:`.impedance` the mechanical-impedance collision avoidance
(242)-(245), and :mod:`.semi_rigid` their sum (241), which turns the leader's and the
neighbours' states into the speed and turn-rate references of the vehicle's own
inner loop. :mod:`.consensus` is the leaderless alternative (beyond the thesis: its
future work) on a communication graph (:mod:`.graph`) that must survive the loss of any
one member.
"""
