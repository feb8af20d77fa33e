//! Task graph placeholder.
