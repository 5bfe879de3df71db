# The soak's device (make soak): truth.yaml's defaults, every non-ideality on, plus one stuck
# angle sensor. Every key not given here is the built-in default (configs/rig/truth.yaml);
# without a model the device steps the host's (--model configs/paper/model.yaml, truth.yaml's).

ideal: false
sensors:
  # the left knee's angle sensor reports its last value for 1 s while the dummy stands
  stuck: {joint: knee, leg: left, from_s: 45.0, to_s: 46.0}
