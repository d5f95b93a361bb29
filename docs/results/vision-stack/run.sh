#!/bin/bash
# Pixel policies on stack at 16.7 Hz (bench/vision_policies.sh): the demonstrations took 9 min 34 s;
# cat uses the lift sweep's tokenizer (trained on lift demonstrations only: a transfer).
exec bash "$(dirname "$0")/../../../bench/vision_policies.sh" stack out/vision-stack
