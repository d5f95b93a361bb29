#!/bin/bash
# Pixel policies on lift at 16.7 Hz (bench/vision_policies.sh): the demonstrations took 4 min 27 s.
exec bash "$(dirname "$0")/../../../bench/vision_policies.sh" lift out/vision
