// Tests of app/render/camera.h: orbit camera matrices and controls, picking rays, the planar (2D)
// view. (The ray intersections are tested in tests/engine/test_ray.cpp.)
#include "app/render/camera.h"

#include <doctest/doctest.h>

#include <cmath>
#include <random>

using namespace vantage;

namespace {

constexpr double kPi = 3.14159265358979323846;

glm::dvec4 clipOf(const OrbitCamera& cam, double aspect, const glm::dvec3& p) {
    return cam.projectionD(aspect) * cam.viewD() * glm::dvec4(p, 1.0);
}

glm::dvec2 pixelOf(const OrbitCamera& cam, const glm::ivec2& vp, const glm::dvec3& p) {
    glm::dvec4 c = clipOf(cam, double(vp.x) / vp.y, p);
    glm::dvec3 ndc = glm::dvec3(c) / c.w;
    return {(ndc.x + 1) * 0.5 * vp.x, (1 - ndc.y) * 0.5 * vp.y};
}

double distanceToRay(const Ray& r, const glm::dvec3& p) {
    double t = glm::dot(p - r.origin, r.dir);
    return glm::length(r.origin + t * r.dir - p);
}

}  // namespace

TEST_CASE("orbit camera: the view matrix sends the eye to the origin and the target down -z") {
    OrbitCamera cam;
    cam.target = {0.3, -0.2, 0.7};
    cam.distance = 2.5;
    cam.yaw = 1.1;
    cam.pitch = -0.4;
    const glm::dvec4 e = cam.viewD() * glm::dvec4(cam.eye(), 1.0);
    CHECK(glm::length(glm::dvec3(e)) < 1e-12);
    const glm::dvec4 t = cam.viewD() * glm::dvec4(cam.target, 1.0);
    CHECK(t.x == doctest::Approx(0.0).epsilon(1e-12));
    CHECK(t.y == doctest::Approx(0.0).epsilon(1e-12));
    CHECK(t.z == doctest::Approx(-2.5));
    // Float matrix agrees with the double one.
    const glm::vec4 ef = cam.view() * glm::vec4(glm::vec3(cam.eye()), 1.0f);
    CHECK(glm::length(glm::vec3(ef)) < 1e-5f);
    // Orthonormal frame, z up.
    CHECK(glm::length(cam.forward()) == doctest::Approx(1.0));
    CHECK(glm::length(cam.up()) == doctest::Approx(1.0));
    CHECK(glm::dot(cam.up(), cam.forward()) == doctest::Approx(0.0).epsilon(1e-12));
    CHECK(glm::dot(cam.right(), cam.up()) == doctest::Approx(0.0).epsilon(1e-12));
    CHECK(cam.up().z > 0.0);
    CHECK(glm::length(cam.target - cam.eye()) == doctest::Approx(2.5));
}

TEST_CASE("orbit camera: orbit keeps the distance to the target, pitch stays inside (-pi/2, pi/2)") {
    OrbitCamera cam;
    cam.target = {1, 2, 3};
    cam.distance = 4.0;
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-2.0, 2.0);
    for (int i = 0; i < 100; ++i) {
        cam.orbit(u(rng), u(rng));
        CHECK(glm::length(cam.eye() - cam.target) == doctest::Approx(4.0));
        CHECK(cam.pitch < kPi / 2);
        CHECK(cam.pitch > -kPi / 2);
        CHECK(std::isfinite(glm::length(cam.up())));
    }
    cam.orbit(0.0, 100.0);
    CHECK(cam.pitch < kPi / 2);
    CHECK(cam.pitch > 1.5);
    CHECK(glm::length(cam.up()) == doctest::Approx(1.0));
}

TEST_CASE("orbit camera: pan moves the target in the view plane, the scene follows the cursor") {
    OrbitCamera cam;
    cam.target = {0.5, 0.5, 0.2};
    const glm::ivec2 vp(800, 600);
    const glm::dvec3 oldTarget = cam.target, oldForward = cam.forward();
    cam.pan(40.0, -25.0, vp.y);
    CHECK(glm::dot(cam.target - oldTarget, oldForward) == doctest::Approx(0.0).epsilon(1e-12));
    CHECK(glm::length(cam.forward() - oldForward) < 1e-15);
    const glm::dvec2 px = pixelOf(cam, vp, oldTarget);
    CHECK(px.x == doctest::Approx(400.0 + 40.0));
    CHECK(px.y == doctest::Approx(300.0 - 25.0));
}

TEST_CASE("orbit camera: zoom scales the distance and keeps it positive") {
    OrbitCamera cam;
    cam.distance = 2.0;
    cam.zoom(0.5);
    CHECK(cam.distance == doctest::Approx(1.0));
    cam.zoom(0.0);
    cam.zoom(-3.0);
    CHECK(cam.distance == doctest::Approx(1.0));
    for (int i = 0; i < 200; ++i) cam.zoom(0.1);
    CHECK(cam.distance > 0.0);
}

TEST_CASE("orbit camera: fit puts all eight box corners inside the frustum") {
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(-5.0, 5.0), s(0.01, 4.0), ang(-3.0, 3.0), p(-1.5, 1.5);
    for (int trial = 0; trial < 50; ++trial) {
        const glm::dvec3 lo(u(rng), u(rng), u(rng));
        const glm::dvec3 hi = lo + glm::dvec3(s(rng), s(rng), s(rng));
        for (double aspect : {0.5, 1.0, 1.777}) {
            OrbitCamera cam;
            cam.yaw = ang(rng);
            cam.pitch = p(rng);
            cam.fit(lo, hi, aspect);
            CHECK(cam.nearPlane > 0.0);
            CHECK(cam.farPlane > cam.nearPlane);
            for (int c = 0; c < 8; ++c) {
                glm::dvec3 corner((c & 1) ? hi.x : lo.x, (c & 2) ? hi.y : lo.y, (c & 4) ? hi.z : lo.z);
                // Any aspect >= the one fitted for also works.
                for (double a : {aspect, aspect * 1.5}) {
                    glm::dvec4 clip = clipOf(cam, a, corner);
                    REQUIRE(clip.w > 0.0);
                    for (int k = 0; k < 3; ++k) {
                        CHECK(clip[k] / clip.w >= -1.0);
                        CHECK(clip[k] / clip.w <= 1.0);
                    }
                }
            }
        }
    }
}

TEST_CASE("pickRay through the projected pixel of a point passes through the point") {
    OrbitCamera cam;
    cam.target = {0.4, 0.6, 0.1};
    cam.distance = 3.0;
    cam.yaw = -0.7;
    cam.pitch = 0.9;
    const glm::ivec2 vp(1280, 720);
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(-0.8, 0.8);
    for (int i = 0; i < 100; ++i) {
        const glm::dvec3 point = cam.target + glm::dvec3(u(rng), u(rng), u(rng));
        const glm::dvec2 px = pixelOf(cam, vp, point);
        const Ray r = pickRay(cam, px, vp);
        CHECK(glm::length(r.dir) == doctest::Approx(1.0));
        CHECK(glm::length(r.origin - cam.eye()) < 1e-12);
        CHECK(distanceToRay(r, point) < 1e-6);
        CHECK(glm::dot(point - r.origin, r.dir) > 0.0);
    }
    // The viewport centre looks at the target.
    const Ray c = pickRay(cam, glm::dvec2(640, 360), vp);
    CHECK(distanceToRay(c, cam.target) < 1e-9);
}

TEST_CASE("PlanarView: pixel <-> world round trip, projection, fit, zoom and pan") {
    PlanarView v;
    v.center = {0.3, 0.7};
    v.pixelsPerUnit = 412.5;
    const glm::ivec2 vp(1000, 640);
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(-3.0, 3.0);
    for (int i = 0; i < 50; ++i) {
        glm::dvec2 w(u(rng), u(rng));
        glm::dvec2 back = v.toWorld(v.toPixel(w, vp), vp);
        CHECK(back.x == doctest::Approx(w.x).epsilon(1e-12));
        CHECK(back.y == doctest::Approx(w.y).epsilon(1e-12));
        // The projection matrix puts w where toPixel says (pixel y down).
        glm::dvec2 px = v.toPixel(w, vp);
        glm::vec4 clip = v.projection(vp) * glm::vec4(float(w.x), float(w.y), 0.0f, 1.0f);
        CHECK(clip.x == doctest::Approx(2.0 * px.x / vp.x - 1.0).epsilon(1e-5));
        CHECK(clip.y == doctest::Approx(1.0 - 2.0 * px.y / vp.y).epsilon(1e-5));
    }
    // World y grows upward, pixel y downward.
    CHECK(v.toPixel({0.3, 0.8}, vp).y < v.toPixel({0.3, 0.7}, vp).y);
    CHECK(v.toPixel(v.center, vp).x == doctest::Approx(500.0));

    v.fit({-1.0, 2.0}, {3.0, 4.0}, vp);
    for (glm::dvec2 c : {glm::dvec2(-1, 2), glm::dvec2(3, 4), glm::dvec2(-1, 4), glm::dvec2(3, 2)}) {
        glm::dvec2 px = v.toPixel(c, vp);
        CHECK(px.x >= 0.0);
        CHECK(px.x <= vp.x);
        CHECK(px.y >= 0.0);
        CHECK(px.y <= vp.y);
    }
    CHECK(v.toPixel({1.0, 3.0}, vp).x == doctest::Approx(500.0));
    CHECK(v.toPixel({1.0, 3.0}, vp).y == doctest::Approx(320.0));

    const glm::dvec2 cursor(123.0, 456.0);
    const glm::dvec2 under = v.toWorld(cursor, vp);
    v.zoomAt(1.7, cursor, vp);
    CHECK(v.toWorld(cursor, vp).x == doctest::Approx(under.x).epsilon(1e-12));
    CHECK(v.toWorld(cursor, vp).y == doctest::Approx(under.y).epsilon(1e-12));
    v.pan({30.0, -12.0});
    const glm::dvec2 moved = v.toPixel(under, vp);
    CHECK(moved.x == doctest::Approx(cursor.x + 30.0));
    CHECK(moved.y == doctest::Approx(cursor.y - 12.0));
}
