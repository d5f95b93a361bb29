D=../shared/data/robosuite-demos
OMP_WAIT_POLICY=passive build/trajcat bench-codecs --data $D/lift/demo.hdf5 $D/stack/demo.hdf5 \
  $D/nut-assembly/demo.hdf5 $D/pick-place/demo.hdf5 --test-data $D/door/demo.hdf5 --name robosuite \
  --input-fs 20 --fs 10,20,40 --codecs dct --sweep dct:coefficients=4 \
  --codec-file out/results/robosuite-20k-default/cat.ckpt --refine-steps 100 --refine-lr 0.05 \
  --threads 2 --no-plot --out out/results/bench-robosuite-20k-refine
