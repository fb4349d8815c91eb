"""Watch a walk in the browser: a run replayed in 3D with its curves, a live walk, a campaign.

- ``zmpwalk view RUN_DIR`` (:func:`zmpwalk.view.server.load_target` and
  :class:`zmpwalk.view.replay.Replay`): the body from the robot model moved by the logged joint
  angles and torso pose, feet and support polygon, ZMP / CoM / capture-point markers with trails,
  pushes as arrows, a time slider with play/pause and speed, the Figs. 11-13 curves with a cursor
  and the metrics;
- ``zmpwalk walk --view [PORT]`` (:class:`zmpwalk.view.live.LivePublisher`): the same scene
  streamed while the walk runs; frames to the page are dropped, never ticks;
- ``zmpwalk view CAMPAIGN_DIR`` (:class:`zmpwalk.view.campaign.CampaignView`): the push-survival
  map of a sweep, each run clickable into its replay.

The page is viser's client (bundled in the ``viser`` package: no CDN, works offline), served on
loopback unless ``--host`` says otherwise. See ``docs/viewer.md``.
"""
