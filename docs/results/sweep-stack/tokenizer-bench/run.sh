cd /work/main
for r in 10 16.7 25 50; do
OMP_WAIT_POLICY=passive nice -n 15 build/trajcat bench-codecs --data out/results/sweep-stack/demos/stack-${r}hz.hdf5 --test-data out/results/sweep-stack/demos/stack-${r}hz.hdf5 --name stack --fs $r --codecs dct,fast --sweep dct:coefficients=2,4,8 --codec-file out/results/sweep-stack/cat.ckpt --max-test-windows 3000 --timing-repeats 3 --threads 1 --no-plot --quiet --out out/results/sweep-stack-bench/${r}hz
done
