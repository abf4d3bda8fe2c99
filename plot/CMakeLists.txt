# plot: labial_plot, line plots with phone labels to PNG (OpenCV drawing).
