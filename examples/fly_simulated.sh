#!/bin/sh
# Flies one flight of `shareguard study run` on shareguard's simulated fleet (t, s1 … s5):
#
#   shareguard study run STUDY.db --fly 'sh examples/fly_simulated.sh'
#
# It flies the reference CSV study run wrote (SHAREGUARD_REFERENCE, already faded in, so no
# hold and no ramp), with the seed study run derived from the plan id (the same flight on every
# attempt and every resumed run), and writes the log where study run reads it (SHAREGUARD_LOG,
# columns t, {axis}_d, {axis}_r, {axis}_a). Exit statuses are shareguard fly's: 0 flown, 2 bad
# input. Replace this script with your robot's (examples/crazyflie/fly_plan.py for a Crazyflie).
set -eu
exec "${SHAREGUARD_BIN:-shareguard}" fly "$SHAREGUARD_ROBOT" \
    --trajectory "$SHAREGUARD_REFERENCE" --hold 0 --ramp 0 \
    --seed "$SHAREGUARD_SEED" --out "$SHAREGUARD_LOG"
