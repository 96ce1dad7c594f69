//! What the vehicle is flying. A mission's navigation steps (`mission::nav::steps`) are planned
//! into a [`route::Route`] (every travel leg planned on the honeycomb); the route is compiled by
//! [`builder`] into a script of primitive operations ([`ops`]), each travel turned into a
//! guidance reference path by [`path`]. Takeoff, Return and goto build their routes the same
//! way. [`route_plan`] shows a route as one planner plan (`hexpilot plan`, `hexpilot smooth`).
pub mod builder;
pub mod ops;
pub mod path;
pub mod route;
pub mod route_plan;
