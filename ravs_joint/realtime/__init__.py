"""The real-time runner (``ravs-joint run``): the servo core on the wall clock with a watchdog.

* :mod:`.clock` — the wall clock and a manual one for tests;
* :mod:`.registry` — what ``--driver`` and ``--camera-source`` name, and their factories;
* :mod:`.sim_driver` — the kinematic simulated robot in real time (``--driver sim``);
* :mod:`.frames` — frames grabbed and detected on their own thread, the rendered source;
* :mod:`.loop` — the loop at the driver's period, its timing, the watchdog's stop;
* :mod:`.run` — one run end to end, writing ``servo``'s run.json and trajectory.npz;
* :mod:`.probe` — the machine's own timing: a lone periodic loop's lateness (``bench clock``).
"""
