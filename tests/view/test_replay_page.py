#!/usr/bin/python3
"""Browser test of the replay page (src/view/replay_page.hpp): a short rho run of the candy
scenario (or of --scenario) writes view.html; headless Chromium opens it and checks that the 3D
scene rendered, that it has one robot part per embedded collision shape, that mesh parts fill
pixels of their own, that the timeline is drawn and that moving the scrubber moves the robot; it
saves a screenshot.

  /usr/bin/python3 tests/view/test_replay_page.py --rhomp build/src/rhomp --out DIR [--scenario YAML] [--screenshot PNG]

Exit 0 on success, 1 on a failed check, 77 (ctest SKIP_RETURN_CODE) when Chromium, chromedriver
or python3-selenium is not installed (scripts/install_dependencies.sh installs them).
"""
import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import time

SOURCE = os.path.abspath(os.path.join(os.path.dirname(__file__), '..', '..'))
CHROMIUM = '/usr/bin/chromium'
CHROMEDRIVER = '/usr/bin/chromedriver'
SKIP = 77


def fail(message):
    print('FAILED: ' + message)
    sys.exit(1)


def small_run(rhomp, out, source, duration):
    """A short rho run of the scenario `source` (included: its paths stay relative to it)."""
    os.makedirs(out, exist_ok=True)
    scenario = os.path.join(out, 'short.yaml')
    with open(scenario, 'w') as f:
        f.write('include: %s\n' % os.path.abspath(source))
        f.write('name: short\n')
        f.write('parameters:\n  duration: %g\n' % duration)
    run_dir = os.path.join(out, 'run')
    shutil.rmtree(run_dir, ignore_errors=True)
    subprocess.run([rhomp, 'run', scenario, '--mode', 'rho', '--plant', 'kinematic', '--out', run_dir],
                   check=True, stdout=subprocess.DEVNULL)
    page = os.path.join(run_dir, 'view.html')
    if not os.path.exists(page):
        fail('rhomp run wrote no ' + page)
    os.remove(page)  # rhomp view rewrites it
    subprocess.run([rhomp, 'view', run_dir], check=True, stdout=subprocess.DEVNULL)
    if not os.path.exists(page):
        fail('rhomp view wrote no ' + page)
    return page


def embedded_data(page):
    text = open(page, encoding='utf-8').read()
    m = re.search(r'<script type="application/json" id="rhomp-data">(.*?)</script>', text, re.S)
    if not m:
        fail(page + ': no embedded data')
    if re.search(r'<script[^>]+src=', text) or re.search(r'<link[^>]+href=', text):
        fail(page + ': refers to an external file (the page must be self-contained)')
    return json.loads(m.group(1))


def browser(width, height):
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for arg in ['--headless=new', '--no-sandbox', '--disable-dev-shm-usage', '--use-gl=angle', '--use-angle=swiftshader',
                '--enable-unsafe-swiftshader', '--hide-scrollbars', '--window-size=%d,%d' % (width, height)]:
        options.add_argument(arg)
    return webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--rhomp', required=True, help='the rhomp executable')
    parser.add_argument('--out', required=True, help='folder for the run and the screenshot')
    parser.add_argument('--page', help='test this view.html instead of making a short run')
    parser.add_argument('--scenario', default=os.path.join(SOURCE, 'models', 'scenarios', 'candy.yaml'),
                        help='scenario of the short run (default: the candy)')
    parser.add_argument('--duration', type=float, default=4.0, help='[s] of the short run')
    parser.add_argument('--screenshot', help='also save the page at --size here (e.g. for the README)')
    parser.add_argument('--size', default='800x500', help='screenshot size WxH')
    parser.add_argument('--frame', type=float, default=0.6, help='shown fraction of the run in the screenshot')
    args = parser.parse_args()

    missing = [p for p in (CHROMIUM, CHROMEDRIVER) if not os.path.exists(p)]
    try:
        import selenium  # noqa: F401
    except ImportError:
        missing.append('python3-selenium')
    if missing:
        print('SKIPPED: not installed: %s (scripts/install_dependencies.sh installs chromium chromium-driver '
              'python3-selenium)' % ', '.join(missing))
        return SKIP

    started = time.time()
    page = os.path.abspath(args.page) if args.page else small_run(os.path.abspath(args.rhomp), os.path.abspath(args.out), args.scenario, args.duration)
    data = embedded_data(page)
    parts = len(data['robot']['parts'])
    frames = len(data['frames']['t'])
    print('page %s: %d frames, %d robot shapes, %d objects, prior %s' %
          (page, frames, parts, len(data['objects']), data['frames']['prior'] is not None))

    width, height = (int(v) for v in args.size.split('x'))
    driver = browser(1000, 760)
    try:
        driver.get('file://' + page)
        for _ in range(100):
            if driver.execute_script('return !!window.rhompReplay'):
                break
            time.sleep(0.1)
        else:
            logs = driver.get_log('browser') if hasattr(driver, 'get_log') else []
            fail('window.rhompReplay never appeared; browser log: %s' % logs)
        replay = 'return window.rhompReplay.'
        checks = []

        def check(ok, message):
            checks.append((ok, message))
            print(('ok     ' if ok else 'FAILED ') + message)

        count = driver.execute_script(replay + 'robotPartCount')
        check(count == parts and parts > 0, 'robot parts drawn: %d, collision shapes embedded: %d' % (count, parts))
        if data['frames']['prior'] is not None:
            prior = driver.execute_script(replay + 'priorPartCount')
            check(prior == parts, 'prior (red wireframe) parts: %d' % prior)
        meshes = sum(1 for part in data['robot']['parts'] if part['kind'] == 'mesh')
        check(driver.execute_script(replay + 'robotMeshCount') == meshes, 'robot mesh parts drawn: %d' % meshes)
        if meshes:  # the pixels only the meshes fill: hidden, the scene has fewer non-white ones
            shown = driver.execute_script(replay + 'sceneStats()')['nonWhite']
            driver.execute_script(replay + 'setMeshesVisible(false)')
            hidden = driver.execute_script(replay + 'sceneStats()')['nonWhite']
            driver.execute_script(replay + 'setMeshesVisible(true)')
            check(shown - hidden > 0.01 * shown, 'meshes fill %d of %d non-white pixels' % (shown - hidden, shown))
        check(driver.execute_script(replay + 'frameCount') == frames, 'frames: %d' % frames)
        check(driver.execute_script(replay + 'objectCount') == len(data['objects']), 'objects: %d' % len(data['objects']))
        scene = driver.execute_script(replay + 'sceneStats()')
        check(scene['fraction'] > 0.02 and scene['colors'] > 20,
              '3D scene rendered: %.1f %% non-white pixels, %d colours (%dx%d)' %
              (100 * scene['fraction'], scene['colors'], scene['width'], scene['height']))
        timeline = driver.execute_script(replay + 'timelineStats()')
        check(timeline['fraction'] > 0.005 and timeline['colors'] > 5,
              'timeline drawn: %.1f %% non-white pixels, %d colours' % (100 * timeline['fraction'], timeline['colors']))

        # The scrubber moves the robot: the right hand's link at two scrubber positions.
        links = driver.execute_script(replay + 'linkNames')
        link = next((l for l in links if l.startswith('r_') and ('wrist' in l or 'finger' in l or 'hand' in l)), links[-1])
        scrubber = driver.find_element('id', 'scrubber')

        def scrub_to(index):
            driver.execute_script("const s = document.getElementById('scrubber'); s.value = String(arguments[0]);"
                                  "s.dispatchEvent(new Event('input'));", index)
            return driver.execute_script(replay + 'linkWorldPosition(arguments[0])', link)
        a = scrub_to(0)
        b = scrub_to(frames - 1)
        moved = sum((x - y) ** 2 for x, y in zip(a, b)) ** 0.5
        check(moved > 0.01, 'scrubber moves the robot: %s moved %.3f m between frame 0 and %d' % (link, moved, frames - 1))
        check(driver.execute_script(replay + 'frame()') == frames - 1 and scrubber.get_attribute('value') == str(frames - 1),
              'scrubber and frame agree')
        # Play advances the frame.
        scrub_to(0)
        driver.execute_script(replay + 'play()')
        for _ in range(100):  # animation frames come slowly on a loaded machine
            time.sleep(0.1)
            if driver.execute_script(replay + 'frame()') > 0:
                break
        driver.execute_script(replay + 'pause()')
        check(driver.execute_script(replay + 'frame()') > 0, 'play advances the replay')
        errors = [e for e in driver.get_log('browser') if e.get('level') == 'SEVERE']
        check(not errors, 'no errors in the browser console%s' % ('' if not errors else ': %s' % errors))

        os.makedirs(args.out, exist_ok=True)
        shot = os.path.join(os.path.abspath(args.out), 'view.png')
        driver.execute_script(replay + 'setFrame(arguments[0])', int(args.frame * (frames - 1)))
        driver.save_screenshot(shot)
        print('screenshot: ' + shot)
        if args.screenshot:
            driver.set_window_size(width, height)
            inner = driver.execute_script('return [window.innerWidth, window.innerHeight]')
            driver.set_window_size(2 * width - inner[0], 2 * height - inner[1])
            time.sleep(0.3)
            driver.execute_script(replay + 'setFrame(arguments[0])', int(args.frame * (frames - 1)))
            os.makedirs(os.path.dirname(os.path.abspath(args.screenshot)), exist_ok=True)
            driver.save_screenshot(args.screenshot)
            print('screenshot: ' + args.screenshot)
    finally:
        driver.quit()
    failed = [m for ok, m in checks if not ok]
    print('%d passed, %d failed (%.1f s)' % (len(checks) - len(failed), len(failed), time.time() - started))
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main())
