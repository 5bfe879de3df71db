# The soak (make soak, issue 14): 60 s of crouch-to-stand with a fault schedule, run with
# --truth configs/rig/truth_soak.yaml (every non-ideality of truth.yaml on, plus a stuck sensor).
# Every key not given here is the built-in default, which configs/rig/rig.yaml documents.
# Expected: the run ends in ready with exit 0, the log complete to t = 60 s (docs/rig.md, Soak).

faults:
  drop_command_fraction: 0.02     # 2 % of the torque frames never sent
  corrupt_crc_fraction: 0.02      # 2 % sent with a bad CRC (the device rejects them)
  delay_command_fraction: 0.02    # 2 % held back ...
  delay_periods: 2                # ... and sent 4 ms late: the device rejects them (counter moved on)
  estop_at_s: 30.0                # standing, balanced
  # released 0.3 s later: the dummy, torque-free, has only begun to buckle and the MBC catches it
  # (after 1 s it has collapsed, and every ENABLE then faults on the joint limits or the speed)
  recover_after_s: 0.3

experiments:
  crouch_to_stand:
    duration_s: 60.0

# the CAN trace of 60 s is about 40 MB: none for the soak
trace: none
