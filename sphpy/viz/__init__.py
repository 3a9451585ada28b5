"""Pictures of a simulation: render (frames as RGB arrays, headless) and viewer (the course's window).

Both import matplotlib; the rest of sphpy imports this package only when it draws.
"""
