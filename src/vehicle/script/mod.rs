//! What the vehicle is flying: a script of primitive operations ([`ops`]) that Takeoff,
//! Mission, Return, Land and goto are compiled into by [`builder`], with every travel leg
//! planned on the honeycomb and turned into a guidance reference path by [`path`].
pub mod builder;
pub mod ops;
pub mod path;
