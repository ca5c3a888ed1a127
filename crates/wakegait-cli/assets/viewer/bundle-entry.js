// Entry of the viewer's three.js bundle (see crates/wakegait-cli/assets/viewer/README.md).
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
window.WAKEGAIT_THREE = { THREE, OrbitControls, GLTFLoader };
