kind: orthosis/controller
schema_version: 1
type: passive
description: "No actuator torque"
