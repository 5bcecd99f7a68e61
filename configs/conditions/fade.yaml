# A residual learner flown as trained and with its correction faded within 150 m of an obstacle
# surface at evaluation only (action.residual_clearance; docs/results.md, "Learning the mission"):
#   python tools/conditions.py --run mission=RUN/seed_1 ... --conditions configs/conditions/fade.yaml --against calm
calm: []
fade_150: [env.overrides.action__residual_clearance=150.0]
