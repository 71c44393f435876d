# The configuration the BlueROV2 description reads (its xacro argument config_file), in the
# form that description's revision reads (`variant`, `accessories`). Written for the uvms
# tests, not part of the published files: the Heavy kit, and one exploreHD camera from the
# description's own accessory macros, at the front of the frame (position ours, a plausible
# camera mount).
variant: heavy
accessories:
  - {type: explorehd_camera, name: camera, xyz: "0.21 0 0.02", rpy: "0 0 0"}
