# A point in the image, in pixels. Origin at the centre of the top-left pixel, x to the right
# (columns), y downwards (rows): the image frame C of the paper (docs/frames.md).
float64 x
float64 y
