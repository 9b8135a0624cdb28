"""Seeing a run: the arm in 3D as a video (:mod:`.animate`, ``flexarm animate``) and as one offline,
interactive HTML page (:mod:`.html_viewer`, ``flexarm view``), both drawn from :mod:`.geometry`
(which reads a run folder and uses :mod:`flexarm.kinematics`).

    from flexarm.viz.animate import animate
    animate("results/base", "results/base/arm.mp4")
    from flexarm.viz.html_viewer import write_viewer
    write_viewer(["results/base", "results/fast"], "compare.html")
"""
