image: maze25.pgm
resolution: 0.16
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
start: [10, 20]
goal: [1, 5]
