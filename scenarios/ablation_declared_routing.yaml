# Ablation (an oracle): each camera never trained is read through the
# trained channel nearest by its declared azimuth and elevation, not the
# one its part detectors pick from its depth image (mns_drake/perception/routing.py;
# docs/view_invariance.md, "Routing from pixels").
recall:
  routing: declared
