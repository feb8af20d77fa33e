image: ok_small.pgm
resolution: [0.05
