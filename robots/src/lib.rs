//! Robot and object models, kinematics and collision (issue 3; in progress).
