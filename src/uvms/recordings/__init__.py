"""Recordings of real vehicles, read once into uvms's conventions (world NED, body FRD, SI).

- :mod:`uvms.recordings.hinsdale`: the pool runs of a BlueROV2 Heavy with a Reach Alpha 5
  (the reader, its checks and conversions);
- :mod:`uvms.recordings.joints`: a recording's joint angles fitted for a replay.

The experiments on them (replay, identification) are in :mod:`uvms.experiments`.
"""
