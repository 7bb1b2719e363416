"""The flight environment: the orbit of a pass, the atmosphere, and the flight condition
(density, speed, thermal speed, dynamic pressure) at time t (:mod:`.condition`).

Imports only the bottom layer (errors, validation); never the model.
"""
